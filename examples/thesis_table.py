"""Print the thesis's examples table: thesis T and iterations next to ours.

Run from the repository root::

    python examples/thesis_table.py            # every example, both methods
    python examples/thesis_table.py 2.1b 5.2   # some of them
"""

import sys

from lagbang.report import format_table, run_examples

if __name__ == "__main__":
    keys = sys.argv[1:] or None
    print(format_table(run_examples(keys)))
