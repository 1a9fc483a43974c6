import sys

from landsight.studies.cli import main

sys.exit(main())
