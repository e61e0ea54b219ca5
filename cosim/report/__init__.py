"""A results folder's report.html: Table 2, the interactive time series, the run's status and a
3D replay of the flight, in one file that opens from disk with no network (docs/report.md).

folder_data.py reads what a folder holds, kinematics.py turns the time series into poses
through model.py's own frames, scene.py downsamples them for the replay, plots.py draws the
time series, page.py assembles the HTML, writer.py is the entry point, video.py the optional
MP4 or GIF."""
