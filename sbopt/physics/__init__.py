"""Pure physics of a span with Stockbridge dampers: functions and small frozen dataclasses, SI
units (frequency in Hz at the boundary, rad/s inside). Three rooms: :mod:`.span_model` (the
span and its harmonic response), :mod:`.wind` (the wind and its energy balance) and
:mod:`.kernels` (the compiled passes the models call). Never imports optimisation, storage,
the report, the service or the CLI."""
