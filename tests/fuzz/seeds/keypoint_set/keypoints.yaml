# The fixture's keypoint set (make_fixture.py).
name: fixture5
keypoints: [head, neck, lwrist, rwrist, hip]
edges: [[head, neck], [neck, lwrist], [neck, rwrist], [neck, hip]]
