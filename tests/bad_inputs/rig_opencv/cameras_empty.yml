%YAML:1.0
---
cameras: []
