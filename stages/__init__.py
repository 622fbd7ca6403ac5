"""One thin command-line module per Make stage: parse arguments, read, call the pipeline, write."""
