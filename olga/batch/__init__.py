"""``olga batch``: many ``olga say`` jobs from one JSON Lines file, on worker processes or a
Dask cluster; resumable, every output written atomically (docs/batch.md).

- ``jobs``      the job list: read and check every line up front; each job as ``olga say``
  arguments, with a fingerprint of what it does
- ``manifest``  the record of finished jobs (what a second run skips)
- ``worker``    one job in a warm worker (``run_job``), the local worker process's loop
- ``pool``      the engines: :class:`~olga.batch.pool.LocalPool` (spawned processes) and
  :class:`~olga.batch.pool.DaskEngine` (``pip install 'olga[dask]'``)
- ``run``       a batch from start to end: skip, run, record, progress, summary, report
- ``cli``       the command line
- ``bench``     ``olga bench batch``: one worker against two on the same jobs
"""
