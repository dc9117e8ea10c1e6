"""Rail irregularity spectra as excitation plugins: the seed paper's eq 5.1
(``xiang2016``), the US FRA vertical-profile classes 1–6 (``us-fra``), the
German high- and low-disturbance spectra (``german-high``, ``german-low``),
the Chinese high-speed ballastless-track spectrum of TB/T 3352-2014
(``chinese-hs``) and a measured PSD read from a CSV file (``measured-psd``)."""

from uqrail.lazy import attach

# Imported on first use: listing the plugin does not load its numerics.
__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "excitation": [
            "ChineseHSIrregularity",
            "FRAIrregularity",
            "GermanHighIrregularity",
            "GermanLowIrregularity",
            "Xiang2016Irregularity",
        ],
        "measured": ["MeasuredPSD", "read_measured_psd"],
        "spectra": [
            "FRA_CLASSES",
            "chinese_hs_vertical",
            "fra_vertical",
            "german_vertical",
            "xiang2016",
        ],
    },
)
