"""examples/notebook.ipynb runs top to bottom (nbclient), on the committed quick EOS table."""

import os

from conftest import ROOT, need


def test_notebook_executes(logs, granlog_bin, tmp_path):
    nbformat = need("nbformat")
    nbclient = need("nbclient")
    need("matplotlib")
    nb = nbformat.read(ROOT / "examples" / "notebook.ipynb", as_version=4)
    os.environ["GRANLOG_NOTEBOOK_LOG"] = str(logs["small"])
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(ROOT / "examples")}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    assert sum(1 for o in outputs if "image/png" in o.get("data", {})) >= 2, "the notebook draws P(v) and a snapshot"
