%YAML:1.0
---
units: m
