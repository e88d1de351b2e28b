{width: 32, height: 24, fx: 20, fy: 20, cx: 15.5, cy: 11.5, distortion: equidistant, coeffs: [0.1, 0.01, 0, 0]}
