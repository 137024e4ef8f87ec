name: e
keypoints: [a, b]
edges: [[a, z]]
