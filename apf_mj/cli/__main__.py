"""``python -m apf_mj.cli``: the ``apf-mj`` command."""

import sys

from apf_mj.cli import main

sys.exit(main())
