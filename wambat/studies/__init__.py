"""Studies and reports over the library: measured tables and figures behind docs/.

- `impact_energy`: the impact's energy and event tables (docs/impact.md);
- `estimation_report`: the Fig. 5-style report of the hybrid estimator;
- `estimation_studies`: the process-noise and real-flight studies of the estimator;
- `online_coefficients`: e_d, e_m estimated online against the offline fits.

The library never imports this package.
"""
