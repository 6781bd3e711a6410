"""Compares the foxglove.* schema records of granlog logs with the official
Foxglove schemas (PyPI foxglove-schemas-protobuf): every message and enum the
record defines must match the published one field for field (name, number,
type, label), and the record must carry exactly the published set of files.

Usage: compare_foxglove_schemas.py LOG.mcap [LOG.mcap ...]
"""
import importlib
import sys

from google.protobuf import descriptor_pb2
from mcap.reader import make_reader


def definitions(files):
    """{full name: (kind, sorted field or value tuples)} of FileDescriptorProtos."""
    out = {}

    def walk(prefix, messages, enums):
        for e in enums:
            out[prefix + e.name] = ("enum", tuple(sorted((v.name, v.number) for v in e.value)))
        for m in messages:
            fields = tuple(sorted((f.name, f.number, f.type, f.label, f.type_name, f.proto3_optional) for f in m.field))
            out[prefix + m.name] = ("message", fields)
            walk(prefix + m.name + ".", m.nested_type, m.enum_type)

    for f in files:
        walk("." + f.package + ".", f.message_type, f.enum_type)
    return out


def official(name):
    """FileDescriptorProtos of foxglove.<name> and everything it imports."""
    module = importlib.import_module(f"foxglove_schemas_protobuf.{name}_pb2")
    seen, todo, files = set(), [module.DESCRIPTOR], []
    while todo:
        fd = todo.pop()
        if fd.name in seen:
            continue
        seen.add(fd.name)
        proto = descriptor_pb2.FileDescriptorProto()
        fd.CopyToProto(proto)
        files.append(proto)
        todo.extend(fd.dependencies)
    return files


def main(paths):
    failures = 0
    checked = set()
    for path in paths:
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        for schema in summary.schemas.values():
            if not schema.name.startswith("foxglove.") or schema.name in checked:
                continue
            checked.add(schema.name)
            ours = descriptor_pb2.FileDescriptorSet.FromString(schema.data).file
            theirs = official(schema.name.split(".", 1)[1])
            a, b = definitions(ours), definitions(theirs)
            files_a, files_b = sorted(f.name for f in ours), sorted(f.name for f in theirs)
            if a != b or files_a != files_b:
                failures += 1
                print(f"MISMATCH {schema.name} ({path})")
                for k in sorted(set(a) | set(b)):
                    if a.get(k) != b.get(k):
                        print(f"  {k}: ours {a.get(k)} official {b.get(k)}")
                if files_a != files_b:
                    print(f"  files: ours {files_a} official {files_b}")
            else:
                print(f"match {schema.name}: {len(a)} definitions in {len(files_a)} files")
    if not checked:
        print("no foxglove schema in the logs")
        return 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
