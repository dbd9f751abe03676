"""``python -m training.synth``: see training/synth/cli.py."""

import sys

from training.synth.cli import main

sys.exit(main())
