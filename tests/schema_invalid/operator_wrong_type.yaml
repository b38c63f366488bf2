# yaml-language-server: $schema=../../schemas/operator.schema.json
# Malformed: an axis value is a number.
- { time_s: 0.0, axes: { left_y: full } }
