"""``python -m dem2d_analysis COMMAND DIR`` with COMMAND one of layout, summary."""
import sys

from . import layout, summary

COMMANDS = {"layout": layout.main, "summary": summary.main}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in COMMANDS:
        print(f"usage: python -m dem2d_analysis {{{','.join(COMMANDS)}}} RUN_DIR",
              file=sys.stderr)
        return 2
    return COMMANDS[argv[0]](argv[1:])


if __name__ == "__main__":
    sys.exit(main())
