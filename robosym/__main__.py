"""``python -m robosym`` and the ``robosym`` command.

The CLI is imported inside the handler, so a Ctrl-C while the libraries load ends with one
line and exit status 130 as well."""

import signal
import sys


def main() -> None:
    try:
        from robosym.interface.cli import main as cli_main

        cli_main()
    except KeyboardInterrupt:
        # a signal still pending (or a second Ctrl-C) must not turn the exit into a
        # traceback-free death by SIGINT halfway through this handler
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        sys.stderr.write("robosym: interrupted before it started; nothing was written\n")
        raise SystemExit(130) from None


if __name__ == "__main__":
    main()
