//! ISO 10819 anti-vibration glove test: the M and H test spectra and pass limits.
