name: three
keypoints: [a, b, c]
edges: [[a, b], [b, c]]
