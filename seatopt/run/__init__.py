"""Running experiments: resumable run folders, executors, the Parquet store, provenance."""
