"""Figures of a result file (``uqrail plot``); needs the ``plot`` extra (matplotlib)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from uqrail import schema
from uqrail.errors import UqrailError

__all__ = ["plot_result", "supported_formats"]

_SOBOL_TOTAL = "sobol_total"
_SOBOL_FIRST = "sobol_first"
_AGGREGATED = ("sobol_first_aggregated", "sobol_total_aggregated")
_SENSITIVITY = "sensitivity"
_PARAMETER = "parameter"


def _pyplot():
    try:
        import matplotlib
    except ImportError as exc:
        raise UqrailError("plotting needs matplotlib: pip install 'uqrail[plot]'") from exc
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def supported_formats() -> set[str]:
    """File suffixes (without the dot) that :func:`plot_result` can write."""
    _pyplot()
    from matplotlib.backend_bases import FigureCanvasBase

    return set(FigureCanvasBase.get_supported_filetypes())


def _members(dataset: xr.Dataset) -> list[dict]:
    """One selection per member of the extra dimensions (velocity, uq_method)."""
    extra = [d for d in (schema.DIM_VELOCITY, schema.DIM_UQ_METHOD) if d in dataset.dims]
    if not extra:
        return [{}]
    stacked = dataset[extra[0]].values
    if len(extra) == 1:
        return [{extra[0]: v} for v in stacked]
    return [{extra[0]: a, extra[1]: b} for a in stacked for b in dataset[extra[1]].values]


def _label(selection: dict) -> str:
    units = {schema.DIM_VELOCITY: " km/h"}
    return ", ".join(
        f"{v:g}{units.get(k, '')}" if isinstance(v, float) else str(v) for k, v in selection.items()
    )


def plot_result(dataset: xr.Dataset, path: str | Path) -> Path:
    """Draw a result: PSD (mean ± SD band for an uncertain run) per output on log
    axes, the CV of the PSD, the difference of each method to the reference
    for a comparison (``uqrail compare``), the total Sobol indices and the
    sensitivities per parameter when present, and the GB5599 index histogram
    of every speed with its fitted PDF and the limits when present.

    Parameters
    ----------
    dataset : xarray.Dataset
        A uqrail result.
    path : str or path-like
        PNG file to write.

    Returns
    -------
    pathlib.Path

    Notes
    -----
    Sobol indices with an interval (``*_interval``) are drawn with it as a
    band, and aggregated indices (``sobol_*_aggregated``) and the Sobol indices
    of scalar indices (``sobol_<index>_first`` / ``_total``: W, a_w, C_Cz, the
    force indices) as bars with their intervals as error bars.
    """
    for dim in (schema.DIM_OUTPUT, schema.DIM_FREQUENCY):
        if dim not in dataset.dims:
            raise UqrailError(f"not a uqrail result: no {dim!r} dimension")
    plt = _pyplot()
    uncertain = schema.VAR_PSD_MEAN in dataset
    if not uncertain and schema.VAR_PSD not in dataset:
        raise UqrailError("the result has neither 'psd' nor 'psd_mean' to plot")
    outputs = list(dataset[schema.DIM_OUTPUT].values)
    has_w = "gb5599_samples" in dataset
    by_parameter = [
        v
        for v in (_SOBOL_TOTAL, _SENSITIVITY)
        if v in dataset and {_PARAMETER, schema.DIM_FREQUENCY} <= set(dataset[v].dims)
    ]
    if f"{_SOBOL_FIRST}_interval" in dataset and _SOBOL_FIRST in dataset:
        by_parameter.insert(0, _SOBOL_FIRST)
    aggregated = [v for v in _AGGREGATED if v in dataset]
    index_sobol = _index_sobol_names(dataset)
    compared = _compared(dataset) if uncertain else []
    rows = len(outputs)
    cols = (
        1
        + int(uncertain)
        + int(bool(compared))
        + int(has_w)
        + len(by_parameter)
        + int(bool(aggregated))
        + int(bool(index_sobol))
    )
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 3.2 * rows), squeeze=False)
    f = dataset[schema.DIM_FREQUENCY].values
    var = schema.VAR_PSD_MEAN if uncertain else schema.VAR_PSD
    units = (
        dataset[schema.COORD_OUTPUT_UNITS].values if schema.COORD_OUTPUT_UNITS in dataset else None
    )
    for i, out in enumerate(outputs):
        ax = axes[i, 0]
        for selection in _members(dataset):
            sel = dataset.sel({schema.DIM_OUTPUT: out, **selection})
            y = sel[var].values
            line = ax.loglog(f, y, label=_label(selection) or ("mean" if uncertain else "PSD"))[0]
            if uncertain:
                sd = sel[schema.VAR_PSD_STD].values
                ax.fill_between(
                    f,
                    np.maximum(y - sd, y * 1e-3),
                    y + sd,
                    alpha=0.25,
                    color=line.get_color(),
                    linewidth=0,
                )
            if "psd_nominal" in sel:
                ax.loglog(f, sel["psd_nominal"].values, "--", color=line.get_color())
        unit = schema.psd_units(str(units[i])) if units is not None else ""
        ax.set_title(f"{out}" + (" (mean ± SD)" if uncertain else ""))
        ax.set_ylabel(f"PSD ({unit})")
        ax.set_xlabel("frequency (Hz)")
        ax.grid(True, which="both", alpha=0.3)
        if len(_members(dataset)) > 1:
            ax.legend(fontsize="small")
        if uncertain:
            ax = axes[i, 1]
            for selection in _members(dataset):
                sel = dataset.sel({schema.DIM_OUTPUT: out, **selection})
                ax.semilogx(f, sel[schema.VAR_PSD_CV].values, label=_label(selection))
            ax.set_title(f"{out}: CV of the PSD")
            ax.set_ylabel("coefficient of variation (1)")
            ax.set_xlabel("frequency (Hz)")
            ax.grid(True, which="both", alpha=0.3)
        if compared:
            _error_panel(axes[i, 2], dataset, out, compared)
        for k, name in enumerate(by_parameter):
            _per_parameter(
                axes[i, 1 + int(uncertain) + int(bool(compared)) + k], dataset, name, out
            )
        if aggregated:
            ax = axes[i, 1 + int(uncertain) + int(bool(compared)) + len(by_parameter)]
            if i == 0:
                _aggregated_bars(ax, dataset, aggregated)
            else:
                ax.axis("off")
        if index_sobol:
            column = 1 + int(uncertain) + int(bool(compared)) + len(by_parameter)
            _index_sobol_bars(axes[i, column + int(bool(aggregated))], dataset, index_sobol, out)
        if has_w:
            _w_histogram(axes[i, -1], dataset, out)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _compared(dataset: xr.Dataset) -> list[str]:
    """The PSD statistics a comparison's error panel draws: none unless the
    result stacks methods along ``uq_method`` and names its reference among them."""
    reference = dataset.attrs.get("reference_method")
    if schema.DIM_UQ_METHOD not in dataset.dims or dataset.sizes[schema.DIM_UQ_METHOD] < 2:
        return []
    if reference not in list(dataset[schema.DIM_UQ_METHOD].values):
        return []
    return [v for v in (schema.VAR_PSD_MEAN, schema.VAR_PSD_STD) if v in dataset]


def _error_panel(ax, dataset: xr.Dataset, out: str, compared: list[str]) -> None:
    """Difference of each method to the reference against frequency,
    ``|x − x_ref| / max_f |x_ref|``, for the mean (solid) and SD (dashed) of the
    PSD; its maximum over frequency is the result's stored ``*_error``."""
    f = dataset[schema.DIM_FREQUENCY].values
    reference = dataset.attrs["reference_method"]
    method_dim = schema.DIM_UQ_METHOD
    styles = {schema.VAR_PSD_MEAN: ("-", "mean"), schema.VAR_PSD_STD: ("--", "SD")}
    methods = list(dataset[method_dim].values)
    others = [m for m in methods if m != reference]
    speeds = (
        [{schema.DIM_VELOCITY: v} for v in dataset[schema.DIM_VELOCITY].values]
        if schema.DIM_VELOCITY in dataset.dims
        else [{}]
    )
    drawn = False
    for method in others:
        m = methods.index(method)  # the colour of the method in the PSD panel
        for selection in speeds:
            sel = dataset.sel({schema.DIM_OUTPUT: out, **selection})
            where = f" ({_label(selection)})" if _label(selection) else ""
            for var in compared:
                ref = sel[var].sel({method_dim: reference}).values
                peak = np.max(np.abs(ref))
                diff = np.abs(sel[var].sel({method_dim: method}).values - ref)
                y = diff / peak if peak > 0 else np.zeros_like(diff)
                style, what = styles[var]
                label = f"{method}{where}: {what}, max {float(np.max(y)):.2g}"
                if not np.any(y > 0):  # exact agreement has no place on a log axis
                    ax.plot([], [], style, color=f"C{m % 10}", label=label)
                    continue
                ax.plot(f, np.where(y > 0, y, np.nan), style, color=f"C{m % 10}", label=label)
                drawn = True
    ax.set_xscale("log")
    if drawn:
        ax.set_yscale("log")
    ax.set_title(f"{out}: difference to {reference}")
    ax.set_ylabel("|x − x_ref| / max |x_ref| (1)")
    ax.set_xlabel("frequency (Hz)")
    ax.grid(True, which="both", alpha=0.3)
    if others:
        ax.legend(fontsize="x-small")


def _per_parameter(ax, dataset: xr.Dataset, name: str, out: str) -> None:
    """One line per uncertain parameter of a (parameter, output, frequency) variable."""
    f = dataset[schema.DIM_FREQUENCY].values
    da = dataset[name].sel({schema.DIM_OUTPUT: out})
    styles = ["-", "--", ":", "-."]
    for m, selection in enumerate(_members(dataset)):
        sel = da.sel({k: v for k, v in selection.items() if k in da.dims})
        for j, parameter in enumerate(sel[_PARAMETER].values):
            y = sel.sel({_PARAMETER: parameter}).transpose(schema.DIM_FREQUENCY).values
            label = str(parameter) + (f" ({_label(selection)})" if _label(selection) else "")
            ax.semilogx(f, y, styles[m % len(styles)], color=f"C{j % 10}", label=label)
            bounds = _interval(dataset, name, out, selection, parameter)
            if bounds is not None:
                ax.fill_between(f, *bounds, color=f"C{j % 10}", alpha=0.2, linewidth=0)
    titles = {
        _SOBOL_TOTAL: "total Sobol index of the PSD",
        _SOBOL_FIRST: "first-order Sobol index of the PSD",
    }
    title = titles.get(name, "sensitivity of the PSD")
    if f"{name}_interval" in dataset:
        level = dataset[f"{name}_interval"].attrs.get("confidence")
        title += f" ({level:g} interval)" if isinstance(level, float) else " (interval)"
    ax.set_title(f"{out}: {title}")
    ax.set_ylabel(f"{name} ({da.attrs.get('units', '?')})")
    ax.set_xlabel("frequency (Hz)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small", ncol=2)


def _interval(dataset: xr.Dataset, name: str, out: str, selection: dict, parameter):
    """Lower and upper bounds of ``name`` against frequency, or ``None``."""
    key = f"{name}_interval"
    if key not in dataset:
        return None
    da = dataset[key].sel({schema.DIM_OUTPUT: out, _PARAMETER: parameter})
    da = da.sel({k: v for k, v in selection.items() if k in da.dims})
    values = da.transpose(schema.DIM_BOUND, schema.DIM_FREQUENCY).values
    return values[0], values[1]


def _aggregated_bars(ax, dataset: xr.Dataset, names: list[str]) -> None:
    """Bars of the aggregated Sobol indices per parameter, with their intervals."""
    drawn = []
    for name in names:
        kind = "first order" if "first" in name else "total"
        for selection in _members(dataset):
            y, error = _bar_values(dataset, name, selection)
            where = f" ({_label(selection)})" if _label(selection) else ""
            drawn.append((y, error, f"{kind}{where}"))
    _draw_bars(ax, list(dataset[names[0]][_PARAMETER].values), drawn, capsize=3)
    band = dataset[names[0]].attrs.get("band", "")
    ax.set_title(f"aggregated Sobol indices{', ' + band if band else ''}", fontsize="small")


def _bar_values(
    dataset: xr.Dataset, name: str, selection: dict
) -> tuple[np.ndarray, np.ndarray | None]:
    """``name`` per parameter at ``selection`` and its error bars (from
    ``<name>_interval``, ``None`` without one)."""
    da = dataset[name]
    y = da.sel({k: v for k, v in selection.items() if k in da.dims}).transpose(_PARAMETER).values
    key = f"{name}_interval"
    if key not in dataset:
        return y, None
    iv = dataset[key]
    iv = iv.sel({k: v for k, v in selection.items() if k in iv.dims})
    lo, hi = iv.transpose(schema.DIM_BOUND, _PARAMETER).values
    return y, np.vstack([np.maximum(y - lo, 0), np.maximum(hi - y, 0)])


def _draw_bars(ax, parameters: list, drawn: list, capsize: int) -> None:
    """Grouped bars, one group per parameter, one bar per ``(y, error, label)``."""
    x = np.arange(len(parameters))
    width = 0.8 / len(drawn)
    for k, (y, error, label) in enumerate(drawn):
        ax.bar(x + (k + 0.5) * width - 0.4, y, width, yerr=error, capsize=capsize, label=label)
    ax.set_xticks(x, [str(p) for p in parameters], rotation=45, ha="right", fontsize="small")
    ax.set_ylabel("index (1)")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="x-small")


def _index_sobol_names(dataset: xr.Dataset) -> list[str]:
    """The Sobol indices of scalar indices (``sobol_<index>_first`` / ``_total``
    over parameter and output, no frequency: gb5599's W, iso2631, en12299, the
    force indices), first-order before total per index."""
    names = []
    for name in map(str, dataset.data_vars):
        if not (name.startswith("sobol_") and name.endswith(("_first", "_total"))):
            continue
        dims = set(dataset[name].dims)
        if {_PARAMETER, schema.DIM_OUTPUT} <= dims and schema.DIM_FREQUENCY not in dims:
            names.append(name)
    return sorted(names, key=lambda n: tuple(n.rsplit("_", 1)))  # by index, then role


def _index_sobol_bars(ax, dataset: xr.Dataset, names: list[str], out: str) -> None:
    """Bars of the scalar indices' Sobol indices at output ``out``, one group per
    parameter, with their intervals as error bars; an index not defined at this
    output (NaN: a force index of an acceleration) is left out."""
    drawn = []
    for name in names:
        for selection in _members(dataset):
            y, error = _bar_values(dataset, name, {schema.DIM_OUTPUT: out, **selection})
            if np.all(np.isnan(y)):
                continue
            index, _, role = name.removeprefix("sobol_").rpartition("_")
            where = f" ({_label(selection)})" if _label(selection) else ""
            kind = "first order" if role == "first" else "total"
            drawn.append((y, error, f"{index}, {kind}{where}"))
    ax.set_title(f"{out}: Sobol indices of the indices", fontsize="small")
    if not drawn:
        ax.text(0.5, 0.5, "no index at this output", ha="center", va="center")
        ax.axis("off")
        return
    _draw_bars(ax, list(dataset[names[0]][_PARAMETER].values), drawn, capsize=2)


def _w_histogram(ax, dataset: xr.Dataset, out: str) -> None:
    """Histogram of the GB5599 stability index samples, fitted PDF, and limit lines,
    for every speed."""
    from scipy import stats

    samples = dataset["gb5599_samples"].sel({schema.DIM_OUTPUT: out})
    for m, selection in enumerate(_members(dataset)):
        color = f"C{m % 10}"
        pick = {k: v for k, v in selection.items() if k in samples.dims}
        values = samples.sel(pick).values.ravel()
        values = values[np.isfinite(values)]
        if values.size == 0:
            continue
        label = _label(selection) or "samples"
        ax.hist(values, bins=40, density=True, alpha=0.4, color=color, label=label)
        if "gb5599_fit_name" in dataset and "gb5599_fit_params" in dataset:
            name_da = dataset["gb5599_fit_name"].sel({schema.DIM_OUTPUT: out})
            params_da = dataset["gb5599_fit_params"].sel({schema.DIM_OUTPUT: out})
            name = str(name_da.sel({k: v for k, v in pick.items() if k in name_da.dims}).values)
            params = params_da.sel({k: v for k, v in pick.items() if k in params_da.dims}).values
            dist = getattr(stats, name, None)
            if dist is not None:
                x = np.linspace(values.min(), values.max(), 200)
                params = params[np.isfinite(params)]
                ax.plot(x, dist.pdf(x, *params), color=color, label=f"fitted {name}")
    if "limit" in dataset.coords:
        for limit in np.atleast_1d(dataset["limit"].values):
            ax.axvline(float(limit), color="k", linestyle="--", linewidth=1)
            ax.annotate(
                f"limit {float(limit):g}",
                (float(limit), 0.95),
                xycoords=("data", "axes fraction"),
                fontsize="x-small",
                ha="right",
                rotation=90,
            )
    ax.set_title(f"{out}: GB5599 stability index W")
    ax.set_xlabel("W (1)")
    ax.set_ylabel("probability density")
    ax.legend(fontsize="small")
