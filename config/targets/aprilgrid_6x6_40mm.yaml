# Kalibr AprilGrid: 6 x 6 tag36h11 tags of 40 mm, 12 mm apart (tagSpacing 0.3), 300 mm across.
target_type: 'aprilgrid'
tagCols: 6
tagRows: 6
tagSize: 0.04
tagSpacing: 0.3
