"""Fitting models to test records: self-damping laws (cvxpy) from measured power per length,
and a damper's messenger stiffness, inertias and loss factor from a datasheet or a measured
impedance curve."""
