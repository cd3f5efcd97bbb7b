"""A run's record in bounded memory: streamed to its file, and kept in memory only as
far as the summary and the figures need it.

:func:`record_run` integrates a :class:`~brakevib.simulation.FixedStepRun` segment after
segment, appends each segment to the ``-o`` file (:class:`~brakevib.results.RecordWriter`)
and hands it to a :class:`Recorder`. A record of at most :data:`KEPT_SAMPLES` rows is
kept whole, so its Dataset, summary and figures are those of
:func:`~brakevib.simulation.simulate` bit for bit. A longer one keeps its last
:data:`KEPT_SAMPLES` rows at full rate (for the spectrum, the final cycle and the
figures) and running summaries of every row (extremes, the means the settling time
needs, per-bin envelopes, stick counts), so its memory does not grow with its duration.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Callable

import numpy as np

from .results import RecordWriter, require_disk
from .simulation import FixedStepRun

KEPT_SAMPLES = 200_000
"""Rows a record keeps in memory: all of a shorter run, the last ones of a longer run."""
ENVELOPE_BINS = 200_000
"""Bins of the per-bin min/max envelope a long run keeps of each summarised variable."""
STICK_THRESHOLD = 1e-3
"""|vr| below which a contact counts as sticking [m/s] (as :func:`~brakevib.analysis.signal.stick_fraction`)."""
SEGMENT_SAMPLES = 1 << 16
"""Samples of a segment of a long run's averaged spectrum (Welch, no overlap)."""
DISK_REMEDY = "lower --sample-rate or shorten --duration"


class Recorder:
    """What a run keeps in memory while its record streams past (see the module).

    ``summarised`` names the variables whose running summaries a long run keeps
    (amplitude, settling time); ``sliding`` the sliding velocities whose stick fraction
    it counts. The running summaries follow the definitions of
    :mod:`brakevib.analysis.signal` (amplitude over the last 20 % of the samples,
    settling against the mean of the last 5 %) and, for ``summarised``, an averaged
    amplitude spectrum of all samples (:meth:`spectrum`).
    """

    def __init__(self, run: FixedStepRun, summarised: tuple[str, ...] = (), sliding: tuple[str, ...] = (),
                 keep: int = KEPT_SAMPLES, bins: int = ENVELOPE_BINS):  # fmt: skip
        self.run = run
        self.samples = run.samples
        self.keep = keep
        self.whole = self.samples <= keep
        self.interval = run.sample_interval
        self._blocks: deque[tuple[np.ndarray, np.ndarray]] = deque()
        self._kept_rows = 0
        self.rows = 0
        n = self.samples
        self.amplitude_from = n - max(2, int(round(0.2 * n)))
        self.final_from = n - max(2, int(round(0.05 * n)))
        self.bin = max(1, math.ceil(n / bins))
        n_bins = math.ceil(n / self.bin)
        self.summarised, self.sliding = summarised, sliding
        self._stats = {
            name: {"min": math.inf, "max": -math.inf, "tail_min": math.inf, "tail_max": -math.inf, "final_sum": 0.0,
                   "bin_min": np.full(n_bins, np.inf), "bin_max": np.full(n_bins, -np.inf)}
            for name in summarised
        }  # fmt: skip
        self._sticking = dict.fromkeys(sliding, 0)
        self._segment = np.empty((SEGMENT_SAMPLES, len(summarised)))
        self._filled = 0
        self._power = np.zeros((SEGMENT_SAMPLES // 2 + 1, len(summarised)))
        self._segments = 0

    def add(self, block) -> None:
        """Take the rows of a block of :meth:`FixedStepRun.blocks` (copying what it keeps)."""
        names = self.run.system.state_names
        times = block["time"].values.copy()
        states = np.stack([block[n].values for n in names], axis=-1)
        self._blocks.append((times, states))
        self._kept_rows += times.size
        while not self.whole and self._kept_rows - self._blocks[0][0].size >= self.keep:
            self._kept_rows -= self._blocks.popleft()[0].size
        start, self.rows = self.rows, self.rows + times.size
        if self.whole:
            return
        rows = np.arange(start, self.rows)
        bins = rows // self.bin
        edges = np.flatnonzero(np.diff(bins, prepend=-1))
        for name, st in self._stats.items():
            x = block[name].values
            st["min"], st["max"] = min(st["min"], x.min()), max(st["max"], x.max())
            late = x[max(0, self.amplitude_from - start) :]
            if late.size:
                st["tail_min"], st["tail_max"] = min(st["tail_min"], late.min()), max(st["tail_max"], late.max())
            st["final_sum"] += float(np.sum(x[max(0, self.final_from - start) :]))
            b = bins[edges]
            st["bin_min"][b] = np.minimum(st["bin_min"][b], np.minimum.reduceat(x, edges))
            st["bin_max"][b] = np.maximum(st["bin_max"][b], np.maximum.reduceat(x, edges))
        for name in self._sticking:
            self._sticking[name] += int(np.count_nonzero(np.abs(block[name].values) < STICK_THRESHOLD))
        if self._stats:
            self._add_to_spectrum(np.stack([block[n].values for n in self.summarised], axis=-1))

    def _add_to_spectrum(self, x: np.ndarray) -> None:
        from .analysis.signal import window_of

        while x.shape[0]:
            take = min(SEGMENT_SAMPLES - self._filled, x.shape[0])
            self._segment[self._filled : self._filled + take] = x[:take]
            self._filled += take
            x = x[take:]
            if self._filled == SEGMENT_SAMPLES:
                seg = self._segment - self._segment.mean(axis=0)
                w = window_of("hann", SEGMENT_SAMPLES)[:, None]
                self._power += np.abs(np.fft.rfft(seg * w, axis=0)) ** 2
                self._segments += 1
                self._filled = 0

    def spectrum(self, band: tuple[float, float] = (0.0, 500.0)):
        """The amplitude spectrum of each ``summarised`` variable over all samples, as
        :func:`~brakevib.analysis.signal.spectrum` lays it out: the root mean square over
        segments of :data:`SEGMENT_SAMPLES` samples (Hann window, mean removed, scaled
        by the coherent gain, so a steady sine of amplitude A peaks at A; Welch's method
        without overlap; the samples after the last whole segment are left out)."""
        import xarray as xr

        from .analysis.signal import window_of

        w = window_of("hann", SEGMENT_SAMPLES)
        freqs = np.fft.rfftfreq(SEGMENT_SAMPLES, self.interval)
        keep = (freqs >= band[0]) & (freqs <= band[1])
        amp = 2.0 * np.sqrt(self._power / max(1, self._segments)) / w.sum()
        system = self.run.system
        units = dict(zip(system.state_names, system.state_units))
        data = {name: ("frequency", amp[keep, j], {"units": units.get(name, ""), "long_name": f"amplitude of {name}"})
                for j, name in enumerate(self.summarised)}  # fmt: skip
        return xr.Dataset(data, coords={"frequency": ("frequency", freqs[keep], {"units": "Hz",
                                                                               "long_name": "frequency"})},
                          attrs={"resolution_hz": 1.0 / (SEGMENT_SAMPLES * self.interval), "window": "hann",
                                 "band_hz": list(band), "segments": self._segments})  # fmt: skip

    def dataset(self):
        """The record kept: the whole run (as :func:`~brakevib.simulation.simulate`
        returns it) or, for a long run, its last :attr:`keep` rows."""
        times = np.concatenate([t for t, _ in self._blocks])[-self.keep :]
        states = np.concatenate([s for _, s in self._blocks])[-self.keep :]
        ds = self.run.dataset(times, states)
        if not self.whole:
            ds.attrs["record_kept"] = f"the last {times.size} of {self.samples} samples"
        return ds

    def amplitude(self, name: str) -> float:
        """Half the peak-to-peak excursion over the last 20 % of the whole run."""
        st = self._stats[name]
        return float((st["tail_max"] - st["tail_min"]) / 2)

    def settling_time(self, name: str, tolerance: float = 0.02) -> float:
        """:func:`~brakevib.analysis.signal.settling_time` of the whole run from its
        envelope: the end of the last bin that leaves the band, so late by less than
        :attr:`resolution` s; NaN where that bin reaches into the last 5 %."""
        st = self._stats[name]
        n = self.samples
        final = st["final_sum"] / (n - self.final_from)
        peak = max(st["max"] - final, final - st["min"])
        if peak == 0:
            return 0.0
        band = tolerance * peak
        outside = np.nonzero((st["bin_max"] - final > band) | (final - st["bin_min"] > band))[0]
        last = min(n - 1, (int(outside[-1]) + 1) * self.bin - 1) if outside.size else -1
        return math.nan if last >= self.final_from else (last + 1) * self.interval

    @property
    def resolution(self) -> float:
        """Width of an envelope bin [s]: the resolution of :meth:`settling_time`."""
        return self.bin * self.interval

    def stick_fraction(self, name: str) -> float:
        """Fraction of all samples with |``name``| < :data:`STICK_THRESHOLD`."""
        return self._sticking[name] / self.samples

    def describe(self, from_kept: list[str], from_whole: list[str]) -> dict:
        """The ``record`` entry of a long run's summary: what was kept, what each number
        was computed from."""
        kept = min(self.keep, self.samples)
        return {"samples": self.samples, "sample_interval_s": self.interval, "kept_samples": kept,
                "kept_from_s": (self.samples - kept) * self.interval, "from_kept_samples": from_kept,
                "from_running_summaries_of_all_samples": from_whole,
                "settling_time_resolution_s": self.resolution}  # fmt: skip


def record_run(run: FixedStepRun, path=None, recorder: Recorder | None = None,
               progress: Callable[[float], None] | None = None, chunk: int = 1 << 16) -> Recorder:  # fmt: skip
    """Integrate ``run``, streaming its record to ``path`` (format by suffix; refused up
    front where it would not fit on that disk) and into ``recorder``. Returns the recorder."""
    recorder = recorder or Recorder(run)
    if path is None:
        for block in run.blocks(progress):
            recorder.add(block)
        return recorder
    require_disk(path, run.samples, run.variables, DISK_REMEDY)
    with RecordWriter(path, chunk=chunk) as writer:
        for block in run.blocks(progress):
            recorder.add(block)
            writer.append(block)
    return recorder


def run_summary(recorder: Recorder) -> dict:
    """:func:`~brakevib.analysis.signal.summary` of a run held by ``recorder``, of any
    system: the run's own for a record kept whole; for a long run, the final state from
    the samples kept, and the spectrum (averaged over segments, :meth:`Recorder.spectrum`),
    amplitude, settling time and stick fraction of all samples from the running
    summaries (of the recorder's ``summarised`` and ``sliding`` variables), said in
    ``record``."""
    from .analysis.signal import dominant_frequency, summary, unit_key

    run = recorder.run
    system = run.system
    out = summary(recorder.dataset(), system=system, p=run.p)
    if recorder.whole:
        return out
    coords = recorder.summarised
    settle = [recorder.settling_time(c) for c in coords]
    spec = recorder.spectrum()
    freq, time = system.frequency_unit, system.time_unit
    out.update({unit_key("dominant_frequency", freq): dominant_frequency(spec),
                unit_key("frequency_resolution", freq): float(spec.attrs["resolution_hz"]),
                "amplitude": {c: recorder.amplitude(c) for c in coords},
                unit_key("settling_time", time): max(settle) if all(math.isfinite(v) for v in settle) else None})
    if recorder.sliding and system.contacts is not None:
        sticking = {name: recorder.stick_fraction(vr) for name, vr in zip(system.contacts.contact_names,
                                                                            recorder.sliding)}  # fmt: skip
        out["stick_fraction"] = next(iter(sticking.values())) if len(sticking) == 1 else sticking
    out["record"] = recorder.describe(["final_state"], [f"{unit_key('dominant_frequency', freq)} (segment-averaged "
                                                        "spectrum)", unit_key("frequency_resolution", freq),
                                                        "amplitude", unit_key("settling_time", time),
                                                        "stick_fraction"])  # fmt: skip
    return out


brake_summary = run_summary
"""The old name of :func:`run_summary` (it summarises a run of any system)."""
