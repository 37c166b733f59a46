"""Studies of the solvers, not library code (the library never imports them): the
validation cases against analytic and published values (``validation``), speed
against error over sizes and options (``speed_vs_error``, ``taichi-fluids bench``)
and the stability maps with the refusals checked against them (``stability``)."""
