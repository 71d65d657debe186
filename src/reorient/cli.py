"""The ``reorient`` command: a thin layer over library calls.

Bad input prints one line (``error: ...``) and exits with status 2; no traceback.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from reorient.errors import ReorientError


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
def cli() -> None:
    """Inertial reorientation of robots: tails, reaction wheels and limbs."""


@cli.command()
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="folder for figures and tables")
def demo(out: Path) -> None:
    """Run the built-in default job (seed 001 quadruped tail stroke)."""
    from reorient.demo import planar_demo

    result = planar_demo(out)
    click.echo(result.summary())
    click.echo(f"figure: {out / 'planar_demo.png'}")


@cli.command()
@click.option("--study", "-s", "studies", type=int, multiple=True,
              help="study number 1-5 (repeatable; default: all five)")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("out/studies"), show_default=True, help="folder for CSV + PNG")
def studies(studies: tuple[int, ...], out: Path) -> None:
    """Reproduce seed 001's simulation studies (sec. 5): peak motor torque, speed, power."""
    import pandas as pd

    from reorient.studies import save_machairas

    for path in save_machairas(out, studies or (1, 2, 3, 4, 5)):
        if path.suffix == ".csv":
            table = pd.read_csv(path)
            click.echo(f"{path.stem}:")
            cols = [c for c in table.columns[:4]]
            click.echo(table[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        click.echo(f"wrote {path}")


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (0 ok, 2 bad input or usage)."""
    try:
        cli.main(args=argv, prog_name="reorient", standalone_mode=False)
    except ReorientError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.ClickException as exc:
        print(f"error: {exc.format_message()}", file=sys.stderr)
        return 2
    except click.exceptions.Abort:
        print("aborted", file=sys.stderr)
        return 1
    return 0


def run() -> None:
    """Console-script wrapper: exit with :func:`main`'s status."""
    raise SystemExit(main())


if __name__ == "__main__":
    run()
