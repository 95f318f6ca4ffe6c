"""python -m harness VERB ...: one command line of verbs (see --help)."""
from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys

from . import verbs
from .errors import BAD_INPUT, OK, USAGE, UserError


def _verb_modules():
    for info in sorted(pkgutil.iter_modules(verbs.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            yield importlib.import_module(f"{verbs.__name__}.{info.name}")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m harness",
        description="Simulate the ADXL335/ADXL100x FMU bench, recompute the paper, log and compare real sensors.",
        epilog="Exit codes: 0 ok, 1 the check or run failed, 2 usage error, 3 bad input (file, preset, value).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="verb", metavar="VERB")
    for mod in _verb_modules():
        vp = sub.add_parser(
            mod.NAME,
            help=mod.HELP,
            description=mod.HELP,
            epilog=getattr(mod, "EPILOG", None),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        vp.add_argument("--json", action="store_true", help="print one JSON object on stdout and nothing else there")
        mod.add_arguments(vp)
        vp.set_defaults(_run=mod.run)
    return p


def main(argv=None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if not getattr(args, "_run", None):
        p.print_help(sys.stderr)
        return USAGE
    try:
        return int(args._run(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `... | head`: the reader left; not an error of ours
        sys.stderr.close()
        return OK
    except UserError as e:
        if getattr(args, "json", False):
            print(json.dumps({"ok": False, "error": str(e)}))
        print(f"error: {e}", file=sys.stderr)
        return BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
