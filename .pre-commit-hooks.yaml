# pre-commit hook: validate linkc model files (and their expect: assertions).
- id: linkc-check
  name: linkc check
  description: Validate linkc model files (format v1) with located errors.
  entry: linkc check
  language: python
  files: \.(ya?ml|json)$
  types_or: [yaml, json]
