"""One retime run: the prepared problem, the resolved options, the pipeline, its result, the
output folder and the command-line job."""
