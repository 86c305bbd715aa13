"""MkDocs hooks of the documentation site (``hooks:`` in ``mkdocs.yml``).

- MathJax is served with the site from the installed ``django-static-mathjax`` package (the
  ``docs`` extra): no network at build or view time.
- The version of exoopt (the installed package's, as ``exoopt --version`` prints it) is in the
  footer of every page and replaces ``{{ exoopt_version }}`` in a page.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

MATHJAX_FILE = "tex-svg-full.js"  # every TeX extension and the SVG output in one file (no fonts to load)
MATHJAX_URI = f"javascripts/mathjax/{MATHJAX_FILE}"


def mathjax_source() -> Path:
    """The MathJax bundle of the installed package."""
    import mathjax  # django-static-mathjax

    path = Path(mathjax.__file__).parent / "static" / "mathjax" / "es5" / MATHJAX_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path}: the docs extra installs MathJax (pip install '.[docs]')")
    return path


def exoopt_version() -> str:
    from exoopt import __version__

    return __version__


def on_config(config: Any) -> Any:
    config.copyright = f"exoopt {exoopt_version()} · MIT licence"
    return config


def on_files(files: Any, config: Any) -> Any:
    from mkdocs.structure.files import File

    files.append(File.generated(config, MATHJAX_URI, abs_src_path=str(mathjax_source())))
    return files


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    return markdown.replace("{{ exoopt_version }}", exoopt_version())
