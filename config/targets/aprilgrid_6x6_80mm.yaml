# Kalibr AprilGrid: 6 x 6 tag36h11 tags of 80 mm, 24 mm apart (tagSpacing 0.3), 600 mm across:
# the synthetic image calibration's target (config/stages/ingest_calibration_images.toml).
target_type: 'aprilgrid'
tagCols: 6
tagRows: 6
tagSize: 0.08
tagSpacing: 0.3
