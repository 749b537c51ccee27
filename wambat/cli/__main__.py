import sys

from wambat.cli import main

sys.exit(main())
