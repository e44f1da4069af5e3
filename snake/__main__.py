import sys

from snake.cli import main

sys.exit(main())
