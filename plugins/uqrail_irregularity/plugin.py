"""Entry point of the built-in rail irregularity spectra (group ``uqrail``).

The spectra are listed by reference: their modules are imported when a study
uses one.
"""

from __future__ import annotations

import uqrail
from uqrail.plugin_ref import PluginRef


@uqrail.hookimpl
def uqrail_excitations() -> list[PluginRef]:
    """Rail irregularity spectra."""
    return [
        PluginRef(
            "uqrail_irregularity.excitation:Xiang2016Irregularity",
            "xiang2016",
            "Rail irregularity of Xiang et al. (2016) eq 5.1 (sign misprint fixed)",
        ),
        PluginRef(
            "uqrail_irregularity.excitation:FRAIrregularity",
            "us-fra",
            "US FRA vertical-profile rail irregularity, track classes 1-6",
        ),
        PluginRef(
            "uqrail_irregularity.excitation:GermanLowIrregularity",
            "german-low",
            "German low-disturbance vertical track profile (high-speed lines)",
        ),
        PluginRef(
            "uqrail_irregularity.excitation:GermanHighIrregularity",
            "german-high",
            "German high-disturbance vertical track profile (high-speed lines)",
        ),
        PluginRef(
            "uqrail_irregularity.excitation:ChineseHSIrregularity",
            "chinese-hs",
            "Chinese high-speed ballastless-track vertical profile (TB/T 3352-2014)",
        ),
        PluginRef(
            "uqrail_irregularity.measured:MeasuredPSD",
            "measured-psd",
            "Measured irregularity PSD from a CSV file, interpolated log-log",
        ),
    ]
