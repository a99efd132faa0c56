"""``python -m seatopt.bench``: :func:`seatopt.bench.frequency.main`.

The form ``seatopt bench`` re-executes itself in to pin BLAS to one thread.
"""

import sys

from seatopt.bench.frequency import main

sys.exit(main())
