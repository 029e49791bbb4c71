"""``lawden lowthrust``: low-thrust transfers with the unified element-based formulation."""

from __future__ import annotations

from pathlib import Path

import typer

app = typer.Typer(no_args_is_help=True)


@app.command("solve")
def solve_cmd(
    case: Path = typer.Argument(..., help="TOML case file (see examples/lowthrust)."),
    objective: str = typer.Option(None, "--objective", help="time | energy | fuel (overrides the case)."),
    elements: str = typer.Option(None, "--elements", help="cartesian | keplerian | equinoctial | mee."),
    json_out: Path = typer.Option(None, "--json", help="Write the result as JSON."),
    plot: Path = typer.Option(None, "--plot", help="Write elements, throttle/S and the transfer to PNG."),
) -> None:
    """Solve a low-thrust case: minimum energy, the eps ladder to minimum fuel, or minimum time."""
    from lawden.errors import InvalidInputError
    from lawden.lowthrust.case import load_case
    from lawden.lowthrust.solve import solve_case

    c = load_case(case)
    obj = objective or c.objective
    els = elements or c.elements
    if obj not in ("time", "energy", "fuel"):
        raise InvalidInputError("--objective", obj, "time, energy or fuel")
    res, tr = solve_case(c, obj, els)
    typer.echo(res.summary())
    if json_out is not None:
        json_out.write_text(res.to_json())
    if plot is not None and res.success:
        from lawden.lowthrust.trajectory import sample
        from lawden.plotting.lowthrust import plot_transfer

        traj = sample(tr, res.unknowns, 1.0 if obj != "fuel" else res.eps)
        plot_transfer(traj, plot, title=f"{c.problem.name}: {obj}, {els}")
    if not res.success:
        raise typer.Exit(1)
