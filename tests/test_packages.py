"""Every package of exoopt imports and appears in ``help()``."""

import pkgutil
import pydoc
from pathlib import Path

import exoopt

ROOT = Path(exoopt.__file__).parent


def test_every_folder_is_a_package_listed_by_help():
    folders = sorted(p.name for p in ROOT.iterdir() if p.is_dir() and any(p.glob("*.py")))
    packages = sorted(m.name for m in pkgutil.iter_modules([str(ROOT)]) if m.ispkg)
    assert folders == packages and "cable" in packages
    text = pydoc.render_doc(exoopt, renderer=pydoc.plaintext)
    for name in packages:
        assert f"{name} (package)" in text


def test_cable_package_names():
    import exoopt.cable as cable

    assert "Mustafa et al." in (cable.__doc__ or "")
    layout = cable.build_layout("3-3", 398, 103, 148, 96)
    assert layout.m == 6 and isinstance(layout, cable.CableLayout)
    assert set(cable.__all__) <= set(dir(cable))
    text = pydoc.render_doc(cable, renderer=pydoc.plaintext)
    assert "workspace" in text and "tensions" in text
