"""``python -m swarm_chem_env.reproduce {reproduce,summarize} ...``"""

import sys

from .cli import main

sys.exit(main())
