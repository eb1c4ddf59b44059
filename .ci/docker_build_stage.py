#!/usr/bin/env python3
"""Read docker/Dockerfile for .ci/docker.sh (issue 16 item 7); no Docker needed.

  docker_build_stage.py copy DOCKERFILE CONTEXT DEST
      Copy into DEST exactly the files that the `build` stage's COPY lines take from the
      build context CONTEXT (less what .dockerignore keeps out of the context), laid out as
      they are under the stage's WORKDIR; print the stage's one RUN command, one argument
      a line, for the caller to run in DEST.
  docker_build_stage.py runtime DOCKERFILE
      Check that the `runtime` stage is `FROM runtime-base AS runtime` and one
      `COPY --from=build SRC DEST`; print DEST (where the binary goes).

Honest by refusing: any instruction, flag, wildcard, JSON form or .dockerignore pattern
that this reader does not understand is an error (exit 1) naming the line, so a
Dockerfile that grows a form it cannot mirror fails CI instead of being checked wrongly.
"""
import os
import re
import shlex
import shutil
import sys


def fail(msg):
    print(f"docker_build_stage.py: {msg}", file=sys.stderr)
    sys.exit(1)


def instructions(path):
    """(line number, INSTRUCTION, rest) for each instruction, continuations joined."""
    out, buf, start = [], "", None
    with open(path) as f:
        lines = f.read().split("\n")
    for n, line in enumerate(lines, 1):
        stripped = line.strip()
        if not buf and (not stripped or stripped.startswith("#")):
            continue
        if buf and stripped.startswith("#"):
            continue  # a comment inside a continued instruction is dropped, as docker does
        if start is None:
            start = n
        if line.rstrip().endswith("\\"):
            buf += line.rstrip()[:-1] + " "
            continue
        buf += line
        word, _, rest = buf.strip().partition(" ")
        out.append((start, word.upper(), rest.strip()))
        buf, start = "", None
    if buf:
        fail(f"{path}: the file ends inside a continued line")
    return out


def stages(path):
    """{stage name: [(line, INSTRUCTION, rest)]}, each starting with its FROM."""
    result, current = {}, None
    for n, word, rest in instructions(path):
        if word == "FROM":
            m = re.fullmatch(r"(\S+)(?:\s+AS\s+(\S+))?", rest, re.IGNORECASE)
            if not m:
                fail(f"{path}:{n}: a FROM this check does not understand: FROM {rest}")
            current = (m.group(2) or str(len(result))).lower()
            result[current] = [(n, word, rest)]
        elif current is None:
            if word != "ARG":
                fail(f"{path}:{n}: {word} before the first FROM")
        else:
            result[current].append((n, word, rest))
    return result


def dockerignore(context):
    """A predicate: is this path (relative, /-separated) kept out of the context?"""
    path = os.path.join(context, ".dockerignore")
    patterns = []
    if os.path.exists(path):
        for n, line in enumerate(open(path), 1):
            p = line.strip()
            if not p or p.startswith("#"):
                continue
            if p.startswith("!") or "[" in p or "\\" in p:
                fail(f"{path}:{n}: a pattern this check does not understand: {p}")
            p = os.path.normpath(p.lstrip("/"))
            rx = ""
            i = 0
            while i < len(p):
                if p.startswith("**/", i):
                    rx += "(?:.*/)?"
                    i += 3
                elif p.startswith("**", i):
                    rx += ".*"
                    i += 2
                elif p[i] == "*":
                    rx += "[^/]*"
                    i += 1
                elif p[i] == "?":
                    rx += "[^/]"
                    i += 1
                else:
                    rx += re.escape(p[i])
                    i += 1
            # A pattern that matches a folder keeps out everything in it.
            patterns.append(re.compile(rx + "(?:/.*)?"))
    return lambda rel: any(rx.fullmatch(rel) for rx in patterns)


def copy_in(context, ignored, src, dest):
    """Copy context path SRC to DEST as COPY does: a folder's contents, not the folder."""
    full = os.path.join(context, src)
    if ignored(src) or not os.path.lexists(full):
        fail(f"COPY {src}: not in the build context"
             + (" (.dockerignore keeps it out)" if os.path.lexists(full) else ""))
    if os.path.isdir(full) and not os.path.islink(full):
        os.makedirs(dest, exist_ok=True)
        for name in sorted(os.listdir(full)):
            # What .dockerignore keeps out of a folder is left out, as docker does; the
            # build then shows whether it was needed.
            if not ignored(f"{src}/{name}"):
                copy_in(context, ignored, f"{src}/{name}", os.path.join(dest, name))
    else:
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        shutil.copy2(full, dest, follow_symlinks=True)


def copy_build_stage(dockerfile, context, dest):
    st = stages(dockerfile)
    if "build" not in st:
        fail(f"{dockerfile}: no stage `AS build`")
    ignored = dockerignore(context)
    workdir, run = None, None
    for n, word, rest in st["build"][1:]:
        where = f"{dockerfile}:{n}"
        if word == "WORKDIR":
            if not rest.startswith("/") or workdir is not None or " " in rest:
                fail(f"{where}: only one absolute WORKDIR is understood: WORKDIR {rest}")
            workdir = os.path.normpath(rest)
        elif word == "COPY":
            if workdir is None:
                fail(f"{where}: COPY before WORKDIR")
            if rest.startswith("[") or rest.startswith("--") or re.search(r"[*?\[$]", rest):
                fail(f"{where}: a COPY form this check does not understand "
                     f"(flags, JSON, wildcards, variables): COPY {rest}")
            args = rest.split()
            if len(args) < 2:
                fail(f"{where}: COPY needs a source and a destination: COPY {rest}")
            *srcs, target = args
            base = os.path.normpath(os.path.join(workdir, target))
            if os.path.relpath(base, workdir).startswith(".."):
                fail(f"{where}: COPY outside the WORKDIR {workdir}: {target}")
            into_dir = target.endswith("/") or target in (".", "./")
            if len(srcs) > 1 and not into_dir:
                fail(f"{where}: several sources need a destination ending in /")
            for src in srcs:
                src_n = os.path.normpath(src)
                if src_n.startswith("..") or os.path.isabs(src_n):
                    fail(f"{where}: a source outside the context: {src}")
                full = os.path.join(context, src_n)
                is_dir = os.path.isdir(full)
                to = base
                if into_dir and not is_dir:
                    to = os.path.join(base, os.path.basename(src_n))
                copy_in(context, ignored, src_n, os.path.join(dest, os.path.relpath(to, workdir)))
        elif word == "RUN":
            if run is not None:
                fail(f"{where}: a second RUN; this check runs exactly one `cargo build`")
            run = shlex.split(rest)
            if run[:2] != ["cargo", "build"] or any(c in rest for c in "&|;$`<>"):
                fail(f"{where}: the build stage's RUN must be one plain `cargo build ...`: RUN {rest}")
        else:
            fail(f"{where}: {word} in the build stage is not understood by this check")
    if run is None:
        fail(f"{dockerfile}: the build stage has no RUN cargo build")
    print("\n".join(run))


def runtime_stage(dockerfile):
    st = stages(dockerfile)
    body = st.get("runtime")
    if not body:
        fail(f"{dockerfile}: no stage `AS runtime`")
    if body[0][2].split()[0] != "runtime-base" or len(body) != 2 or body[1][1] != "COPY":
        fail(f"{dockerfile}:{body[0][0]}: the runtime stage must be `FROM runtime-base AS runtime` "
             "and one `COPY --from=build SRC DEST`: CI builds that stage's image as "
             "runtime-base plus its own binary and would not test anything else")
    args = body[1][2].split()
    if len(args) != 3 or args[0] != "--from=build":
        fail(f"{dockerfile}:{body[1][0]}: not understood: COPY {body[1][2]}")
    print(args[2])


def main():
    if len(sys.argv) == 5 and sys.argv[1] == "copy":
        copy_build_stage(*sys.argv[2:])
    elif len(sys.argv) == 3 and sys.argv[1] == "runtime":
        runtime_stage(sys.argv[2])
    else:
        fail(__doc__)


if __name__ == "__main__":
    main()
