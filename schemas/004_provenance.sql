-- phasegest feature store, schema version 4: provenance (issue #13).
-- What made a stage run or a model, as a JSON object (cli/pg_provenance.h):
-- version (git describe of the build), compiler, cflags, blas (OpenBLAS's
-- configuration string), kernel (the kernel OpenBLAS ran), threads, cpu and
-- guarantee ("yes", or "no: why" the bytes may differ from other machines).
-- NULL for rows written before schema 4. It is no part of any stage key or
-- training key: re-runs stay no-ops and stores stay comparable.
-- A model's provenance is that of its last checkpoint's run.

ALTER TABLE stage_run ADD COLUMN provenance TEXT;
ALTER TABLE model ADD COLUMN provenance TEXT;
