"""The documentation site's generated pages: the command line, parameters, controls and package layout
from the code's own tables (reference.py), and one page per run of bench/results/ (results.py);
mkdocs builds them through hook.py (mkdocs.yml names it)."""
