"""Demo of the COSMOS controller (placeholder: the lead replaces this module)."""

import sys


def main(argv=None):
    """Run the demo; for now only say that it is not written yet."""
    print('demo not yet written')
    return 1


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
