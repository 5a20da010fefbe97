image_width: 1280
image_height: 720
camera_name: rational_polynomial_example
camera_matrix:
  rows: 3
  cols: 3
  data: [605.27, 0.0, 638.12, 0.0, 605.27, 367.94, 0.0, 0.0, 1.0]
distortion_model: rational_polynomial
distortion_coefficients:
  rows: 1
  cols: 8
  data: [0.513, -2.612, 0.00068, -0.00031, 1.527, 0.392, -2.433, 1.452]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [605.27, 0.0, 638.12, 0.0, 0.0, 605.27, 367.94, 0.0, 0.0, 0.0, 1.0, 0.0]
