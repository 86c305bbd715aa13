"""Running the command line in-process."""

from exoopt.cli import main


def run(args, capsys):
    """``(exit status, stdout, stderr)`` of ``exoopt ARGS``."""
    rc = main(args)
    out = capsys.readouterr()
    return rc, out.out, out.err


def write(path, text):
    """Write ``text`` to ``path`` and return it as a string."""
    path.write_text(text)
    return str(path)
