"""The names of a campaign folder's files, without pyarrow: a report or a plot tells a campaign
folder from a run's by them where the [campaign] extra is not installed."""
RUN_FILE, PARTS = "runs.parquet", "runs.parts"
MANIFEST, SERIES = "campaign.json", "series"
