"""Makes ``controller.kind = "pure_pursuit"`` known to pytest's scenario items here."""

from pure_pursuit import PurePursuit

import apf_mj

apf_mj.register_controller("pure_pursuit", PurePursuit)
