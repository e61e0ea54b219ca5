"""Fitting what the paper does not print to its Table 2 (`uam-cosim calibrate`,
docs/campaigns.md#calibration): a calibration file, the evaluation of candidates on the campaign
engine's workers, the fit with its identifiability, and the report."""
