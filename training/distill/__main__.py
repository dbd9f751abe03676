"""``python -m training.distill``: see training/distill/cli.py."""

import sys

from training.distill.cli import main

sys.exit(main())
