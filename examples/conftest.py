"""Makes ``controller.kind = "pure_pursuit"`` known to pytest's scenario items here."""

import apf_mj
from pure_pursuit import PurePursuit

apf_mj.register_controller("pure_pursuit", PurePursuit)
