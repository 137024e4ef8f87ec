name: none
keypoints: []
