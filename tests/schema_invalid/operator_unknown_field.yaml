# yaml-language-server: $schema=../../schemas/operator.schema.json
# Malformed: `button` is not an operator field (`buttons` is).
- { time_s: 0.0, button: [next] }
