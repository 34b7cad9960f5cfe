"""mrid from Python: fit MR damper bench data, and use the identified damper.

The functions take the options of the command of the same name, spelt as
keywords: ``mrid fit CAMPAIGN --cutoff-hz 36 --robust --start c0=1`` is
``mrid.fit(CAMPAIGN, cutoff_hz=36, robust=True, start={"c0": 1})``. A switch is
True or False, an option that repeats (``--runs``, ``--exclude``) takes a list,
and None leaves an option unset. Arrays in and out are numpy arrays of
float64; units are mm, mm/s, N, A, s, as everywhere in mrid.

Errors are ``mrid.Error`` (a ValueError) with mrid's own message, naming the
file, the run or the option; an unknown keyword is a TypeError. What ``mrid
fit`` warns of is issued as ``mrid.MridWarning`` and kept in ``Fit.warnings``.
"""
from os import fspath as _fspath

from ._mrid import Damper, Error, Fit, __version__
from . import _mrid

__all__ = ["Damper", "Error", "Fit", "MridWarning", "fit", "fit_arrays", "load_fit", "__version__"]


class MridWarning(UserWarning):
    """A warning of mrid's (a run poorly identified, a current beyond the fit, ...)."""


def fit(campaign, model=None, *, allow_unconverged=False, **options):
    """Conditions and fits a campaign, as ``mrid fit`` does; returns a Fit.

    campaign: a folder of bench ``.mat`` files, a folder holding a
    ``campaign.toml``, or the manifest itself. model: a family (``boucwen``,
    the thesis model; ``boucwen-tanh``, ``boucwen-power``, ``tanh``,
    ``spencer``) or ``auto``; None keeps the manifest's, else boucwen.
    options: the flags of ``mrid fit`` (``cutoff_hz``, ``causal``, ``thesis``,
    ``lenient``, ``cycles``, ``skip_cycles``, ``free_n``, ``robust``,
    ``multistart``, ``max_iterations``, ``current_lag_hz``, ``runs``,
    ``exclude``, ``first_sample``, ``last_sample``, ``start``, ``lower``,
    ``upper``, ``degree``, ``threads``). A fit that did not converge raises
    mrid.Error unless allow_unconverged is True (the command's
    ``--allow-unconverged``).
    """
    if model is not None:
        options["model"] = model
    return _mrid._fit(_fspath(campaign), options, allow_unconverged)


def fit_arrays(runs, /, model=None, *, name="arrays", stroke=None, allow_unconverged=False, **options):
    """Fits runs given as arrays, as ``mrid fit`` fits a campaign's runs.

    runs: a sequence of dicts, one a run, each with ``x`` (displacement, mm),
    ``F`` (force, N), ``current`` (the run's coil current, A) and either
    ``t`` (sample times, s; uniform within 1 %) or ``rate`` (Hz), and
    optionally ``name`` (named in errors and in the record; default runN).
    The arrays are taken as calibrated, as a loader leaves a recorded run.
    stroke: (frequency_hz, amplitude_mm), what a manifest's [stroke] states
    (default: measured). name: the campaign's name. model and options: as
    for fit; ``runs`` and ``exclude`` select among the runs given.
    """
    if model is not None:
        options["model"] = model
    if stroke is not None:
        stroke = (float(stroke[0]), float(stroke[1]))
    return _mrid._fit_arrays(list(runs), name, stroke, options, allow_unconverged)


def load_fit(path):
    """Reads a fit.json written by ``mrid fit`` (or Fit.save), or the output folder holding it."""
    return _mrid._load_fit(_fspath(path))


def _validate(self, campaign, **options):
    """Predicts a campaign's runs with this fit (no refit), as ``mrid validate`` does.

    Returns what validation.json holds, as a dict: each run's scores
    (``runs[k]['nrmse']`` in fractions of peak force, ``rmse_n``, ``r2``, ...),
    the worst scores and the warnings. options: the flags of ``mrid validate``
    that choose and condition the runs (``runs``, ``exclude``,
    ``calibrate_level``, ``cutoff_hz``, ``first_sample``, ...).
    """
    return self._validate(_fspath(campaign), options)


def _tables(self, stroke=None, **options):
    """Forward and inverse lookup grids, as ``mrid tables`` builds them.

    stroke: (frequency_hz, amplitude_mm) of the tables; default the
    campaign's single stroke. options: the flags of ``mrid tables`` (``v_min``,
    ``v_max``, ``v_step``, ``i_min`` ... ``f_step``, ``thesis_grid``,
    ``from_data``). Returns a dict of ndarrays: the axes ``velocity_mm_s``,
    ``current_a``, ``force_n``; the forward grids ``force_accel_n`` and
    ``force_decel_n`` (current x velocity); the inverse grids
    ``current_accel_a`` and ``current_decel_a`` (velocity x force) with their
    ``*_saturation`` codes (0 achieved, 1 below, 2 above the achievable
    forces); ``force_*_flags``; and ``stroke``, ``source``, ``warnings``.
    """
    if stroke is not None:
        stroke = (float(stroke[0]), float(stroke[1]))
    return self._tables(stroke, options)


def _simulate(self, t, x, current, v=None):
    """The fitted damper's force [N] along a signal, as ``mrid simulate`` computes it.

    t: sample times [s], strictly increasing; x: displacement [mm] as given
    (not filtered, not centred); current: the driver's current [A], a number
    or one per sample; v: velocity [mm/s], default the three-point derivative
    of x. The model starts from rest at the first sample, as ``mrid
    validate`` starts a record. Fit.damper().simulate also returns the states.
    """
    return self.damper().simulate(t, x, current, v)["force_n"]


Fit.validate = _validate
Fit.tables = _tables
Fit.simulate = _simulate
