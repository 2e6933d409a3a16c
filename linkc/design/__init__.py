"""Design at scale: parameter sweeps and path synthesis over many designs of one model.

A *design* is one vector of simple-parameter values of a compiled linkage. Many designs of
one model share its generated kernels (only the parameter constants differ), so they are
solved together, one design per row of a batch (:mod:`linkc.design.batch`,
:mod:`linkc.design.march`). Work is split into chunks of design indices that a scheduler
(serial, processes or Dask, :mod:`linkc.design.schedulers`) evaluates anywhere: a chunk is
described by the job and its index range only, the designs are generated where it runs.
"""
