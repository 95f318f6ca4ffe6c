"""The generated interface doc agrees with the definitions (regenerate: tools/gen_docs.py)."""
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_interface_doc_is_up_to_date():
    spec = importlib.util.spec_from_file_location("gen_docs", ROOT / "tools" / "gen_docs.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert (ROOT / "docs" / "interface.md").read_text() == gen.render(), "run tools/gen_docs.py"
