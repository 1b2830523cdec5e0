"""Running problems: one optimisation run and its tables, sweeps over spans and inputs
(resumable, on joblib workers or a Dask cluster), the line's distances, the installation
schedule, and work estimates before a run."""
