name: e
keypoints: [a, b]
edges: [[a, a]]
