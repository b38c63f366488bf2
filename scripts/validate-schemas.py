#!/usr/bin/env python3
"""Validates YAML files against the JSON Schemas in schemas/, independently of serpens' parser.

Each file names its schema in its first line (`# yaml-language-server: $schema=PATH`, relative
to the file). Usage: validate-schemas.py FILE... ; `--expect-invalid` inverts the verdict (every
file must be rejected). Prints one line per file and exits 1 if any verdict is wrong, 2 on bad
input. Needs python3-jsonschema (Draft 2020-12) and python3-yaml.
"""
import json
import os
import re
import sys

import jsonschema
import yaml

PREFIX = "# yaml-language-server: $schema="


class Yaml12Loader(yaml.SafeLoader):
    """PyYAML reads YAML 1.1, where `3.0e8` (no exponent sign) is a string; serpens' loader and
    the editors' yaml-language-server read YAML 1.2, where it is a float. Floats as in 1.2."""


Yaml12Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def schema_of(path):
    with open(path, encoding="utf-8") as f:
        first = f.readline().strip()
    if not first.startswith(PREFIX):
        raise ValueError(f"{path}: first line is not `{PREFIX}...`")
    return os.path.normpath(os.path.join(os.path.dirname(path), first[len(PREFIX):]))


def main(argv):
    expect_invalid = "--expect-invalid" in argv
    files = [a for a in argv if a != "--expect-invalid"]
    wrong = 0
    for path in files:
        try:
            with open(schema_of(path), encoding="utf-8") as f:
                schema = json.load(f)
            jsonschema.Draft202012Validator.check_schema(schema)
            with open(path, encoding="utf-8") as f:
                doc = yaml.load(f, Loader=Yaml12Loader)
        except (OSError, ValueError, yaml.YAMLError, jsonschema.SchemaError) as e:
            print(f"error: {e}")
            return 2
        errors = list(jsonschema.Draft202012Validator(schema).iter_errors(doc))
        if errors:
            first = errors[0]
            where = "/".join(str(p) for p in first.absolute_path)
            print(f"invalid {path}: at `{where}`: {first.message}")
        else:
            print(f"valid {path}")
        if bool(errors) != expect_invalid:
            wrong += 1
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
