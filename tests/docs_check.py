#!/usr/bin/env python3
"""Checks that the documentation matches the repository and the program.

Usage: python3 tests/docs_check.py REPO_ROOT VORBENCH_BINARY

(a) Every `vorbench SUBCOMMAND [--flag ...]` documented in README.md and docs/*.md (inline code
    spans, table rows, and code-block lines starting with `vorbench` or `./vorbench`) names a
    subcommand that `VORBENCH_BINARY --help` lists, and every flag written after it appears in
    `VORBENCH_BINARY SUBCOMMAND [SUB-SUBCOMMAND] --help`. `--tol-*` stands for any flag with
    that prefix.
(b) Every relative markdown link `[x](path#anchor)` and every backticked repository path
    (top folder engine, models, sim, vision, robot, experiment, common, apps, tests, scenarios,
    docs, python or .ci, or a root-level *.md) in the documentation files exists in the
    repository; an #anchor into a markdown file names one of its headings. Run outputs
    (*.csv, *.png, *.npy, *.json, *.mp4 outside docs/) are not checked. References to
    docs/*.md in any tracked file (code comments) are checked the same way.
(c) No tracked file mentions the project-external reference folder.

Prints one line per failure, `file:line: what`, and exits 1 if there is any; 0 otherwise.
Standard library only.
"""

import glob
import os
import re
import shlex
import subprocess
import sys

DOC_FILES = ["README.md", "DEVELOPERS.md", "CHANGELOG.md", "robot/README.md", "models/README.md"]
COMMAND_DOC_FILES = ["README.md"]  # plus docs/*.md
PATH_TOP_FOLDERS = {"engine", "models", "sim", "vision", "robot", "experiment", "common", "apps",
                    "tests", "scenarios", "docs", "python", ".ci"}
OUTPUT_SUFFIXES = (".csv", ".png", ".npy", ".json", ".mp4")
# Commands the ./vorbench build script handles itself, not the program.
SCRIPT_COMMANDS = {"test"}
# Written in two parts so that this file does not match its own check (c).
FORBIDDEN = ["shared" + "/reference", ".." + "/shared"]

failures = []


def fail(path, line, message):
    failures.append(f"{path}:{line}: {message}")


# ---------------------------------------------------------------------------------------------
# Markdown reading


def read_lines(root, rel):
    with open(os.path.join(root, rel), encoding="utf-8") as f:
        return f.read().split("\n")


def split_code(lines):
    """Yields (line_number, text, in_fence) for each line; fence marker lines are skipped."""
    in_fence = False
    for number, line in enumerate(lines, 1):
        if line.lstrip().startswith("```"):
            in_fence = not in_fence
            continue
        yield number, line, in_fence


INLINE_CODE = re.compile(r"(`+)(.+?)\1")


def inline_spans(text):
    return [m.group(2).strip() for m in INLINE_CODE.finditer(text)]


def slug(heading):
    """GitHub's anchor for a heading."""
    text = heading.strip().lower()
    text = text.replace("`", "")
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors_of(root, rel, cache={}):
    if rel not in cache:
        found = set()
        counts = {}
        for _, line, in_fence in split_code(read_lines(root, rel)):
            m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if in_fence or not m:
                continue
            base = slug(m.group(2))
            n = counts.get(base, 0)
            counts[base] = n + 1
            found.add(base if n == 0 else f"{base}-{n}")
        cache[rel] = found
    return cache[rel]


# ---------------------------------------------------------------------------------------------
# (a) commands and flags


def run_help(binary, words):
    try:
        done = subprocess.run([binary] + words + ["--help"], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, timeout=60, check=False)
    except (OSError, subprocess.TimeoutExpired) as e:
        return None, str(e)
    return done.stdout.decode("utf-8", "replace"), None


def subcommands_in(help_text):
    names = set()
    in_section = False
    for line in help_text.split("\n"):
        if re.match(r"^\S.*:\s*$", line):
            in_section = line.strip().lower().startswith("subcommands")
            continue
        if in_section:
            m = re.match(r"^\s+(\S+)", line)
            if m:
                names.add(m.group(1))
    return names


FLAG = re.compile(r"(?<![\w-])(--[A-Za-z0-9][A-Za-z0-9-]*)(\*?)")


def flags_in(help_text):
    return {m.group(1) for m in FLAG.finditer(help_text)}


class Program:
    def __init__(self, binary):
        self.binary = binary
        self.help = {}

    def help_for(self, words):
        key = tuple(words)
        if key not in self.help:
            self.help[key] = run_help(self.binary, list(words))
        return self.help[key]


def documented_commands(root):
    """(file, line, command text) for every documented vorbench command line."""
    files = COMMAND_DOC_FILES + sorted(os.path.relpath(p, root)
                                       for p in glob.glob(os.path.join(root, "docs", "*.md")))
    found = []
    for rel in files:
        if not os.path.exists(os.path.join(root, rel)):
            continue
        for number, line, in_fence in split_code(read_lines(root, rel)):
            if in_fence:
                text = line.split(" #")[0].strip()
                if re.match(r"^(\./)?vorbench\s", text + " "):
                    found.append((rel, number, text))
                continue
            for span in inline_spans(line):
                if re.match(r"^(\./)?vorbench(\s|$)", span):
                    found.append((rel, number, span))
    return found


def command_words(text):
    """The words after `vorbench` up to the first flag or placeholder, and the rest."""
    text = text.replace("\\|", "|")
    try:
        tokens = shlex.split(text)
    except ValueError:
        tokens = text.split()
    return tokens[1:]


def check_commands(root, binary):
    if not binary or not os.path.isfile(binary) or not os.access(binary, os.X_OK):
        fail(binary or "(binary)", 0, "the vorbench binary is missing or not executable: "
             "documented commands and flags were not checked")
        return
    program = Program(binary)
    main_help, error = program.help_for([])
    if error or not main_help:
        fail(binary, 0, f"`{binary} --help` failed: {error}")
        return
    top = subcommands_in(main_help)
    for rel, number, text in documented_commands(root):
        words = command_words(text)
        if not words or words[0].startswith("-"):
            continue
        sub = words[0]
        if text.startswith("./vorbench") and sub in SCRIPT_COMMANDS or sub in SCRIPT_COMMANDS:
            continue
        if sub not in top:
            fail(rel, number, f"`{text}`: `vorbench {sub}` is not a subcommand of the program "
                 f"(not in `vorbench --help`)")
            continue
        path = [sub]
        sub_help, error = program.help_for(path)
        if error or sub_help is None:
            fail(rel, number, f"`{text}`: `vorbench {sub} --help` failed: {error}")
            continue
        nested = subcommands_in(sub_help)
        if nested and len(words) > 1 and not words[1].startswith("-"):
            if words[1] in nested:
                path.append(words[1])
                sub_help, error = program.help_for(path)
                if error or sub_help is None:
                    fail(rel, number, f"`{text}`: `vorbench {' '.join(path)} --help` failed")
                    continue
            elif "positionals:" not in sub_help.lower():  # a command with positionals takes others
                fail(rel, number, f"`{text}`: `vorbench {sub} {words[1]}` is not a subcommand "
                     f"(not in `vorbench {sub} --help`)")
                continue
        known = flags_in(sub_help)
        rest = " ".join(words[len(path):])
        for m in FLAG.finditer(rest):
            flag, wildcard = m.group(1), m.group(2)
            if wildcard:
                ok = any(k.startswith(flag) for k in known)
            else:
                ok = flag in known
            if not ok:
                fail(rel, number, f"`{text}`: flag {flag}{wildcard} is not in "
                     f"`vorbench {' '.join(path)} --help`")


# ---------------------------------------------------------------------------------------------
# (b) links and paths


def tracked_files(root):
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "-z"], stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL, check=True).stdout
        files = [f for f in out.decode("utf-8", "replace").split("\0") if f]
        if files:
            return files
    except (OSError, subprocess.CalledProcessError):
        pass
    files = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = [d for d in dirnames if d != ".git" and not d.startswith("build")]
        for name in filenames:
            files.append(os.path.relpath(os.path.join(dirpath, name), root))
    return files


class Repo:
    def __init__(self, root):
        self.root = root
        self.files = set(f.replace(os.sep, "/") for f in tracked_files(root))
        self.dirs = set()
        for f in self.files:
            parts = f.split("/")
            for i in range(1, len(parts)):
                self.dirs.add("/".join(parts[:i]))

    def exists(self, rel):
        rel = os.path.normpath(rel).replace(os.sep, "/")
        if rel in (".", ""):
            return True
        return rel in self.files or rel in self.dirs


def check_target(repo, rel_doc, number, target, base_dir, what):
    path, _, anchor = target.partition("#")
    if path:
        resolved = os.path.normpath(os.path.join(base_dir, path)).replace(os.sep, "/")
        if resolved.startswith(".."):
            fail(rel_doc, number, f"{what} `{target}` points outside the repository")
            return
        if not repo.exists(resolved):
            fail(rel_doc, number, f"{what} `{target}`: {resolved} is not in the repository")
            return
    else:
        resolved = rel_doc
    if anchor and resolved.endswith(".md") and resolved in repo.files:
        if anchor.lower() not in anchors_of(repo.root, resolved):
            fail(rel_doc, number, f"{what} `{target}`: no heading with anchor #{anchor} "
                 f"in {resolved}")


LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
PATH_TOKEN = re.compile(r"^[A-Za-z0-9_.\-/]+(#[\w\-]+)?$")


def looks_like_repo_path(token):
    path = token.split("#")[0]
    if not path or any(c in token for c in "<>*{}$") or "..." in token:
        return False
    if not PATH_TOKEN.match(token):
        return False
    if "/" not in path:
        return path.endswith(".md") and path[0].isupper()
    top = path.split("/")[0]
    if top not in PATH_TOP_FOLDERS:
        return False
    if path.lower().endswith(OUTPUT_SUFFIXES) and top != "docs":
        return False
    return True


def check_doc_links(repo):
    docs = [d for d in DOC_FILES if d in repo.files or os.path.exists(os.path.join(repo.root, d))]
    docs += sorted(os.path.relpath(p, repo.root).replace(os.sep, "/")
                   for p in glob.glob(os.path.join(repo.root, "docs", "*.md")))
    for rel in docs:
        base_dir = os.path.dirname(rel)
        for number, line, in_fence in split_code(read_lines(repo.root, rel)):
            if in_fence:
                continue
            without_code = INLINE_CODE.sub("", line)
            for m in LINK.finditer(without_code):
                target = m.group(1)
                if re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target):
                    continue  # a URL
                check_target(repo, rel, number, target, base_dir, "link")
            for span in inline_spans(line):
                for token in span.replace("\\|", " ").split():
                    token = token.strip("[](),;:'\"").rstrip(".")
                    if looks_like_repo_path(token):
                        check_target(repo, rel, number, token, "", "path")


DOCS_REFERENCE = re.compile(r"(?<![\w/.-])(docs/[\w\-/]+\.md)(#[\w\-]+)?")


def check_code_references(repo):
    doc_set = set(DOC_FILES) | {f for f in repo.files if f.startswith("docs/")}
    for rel in sorted(repo.files):
        if rel in doc_set or rel == "tests/docs_check.py":
            continue
        text = read_text(repo.root, rel)
        if text is None:
            continue
        for number, line in enumerate(text.split("\n"), 1):
            for m in DOCS_REFERENCE.finditer(line):
                check_target(repo, rel, number, m.group(1) + (m.group(2) or ""), "", "reference")


# ---------------------------------------------------------------------------------------------
# (c) no outside reference


def read_text(root, rel):
    try:
        with open(os.path.join(root, rel), "rb") as f:
            data = f.read()
    except OSError:
        return None
    if b"\0" in data[:8192]:
        return None
    return data.decode("utf-8", "replace")


def check_no_outside_reference(repo):
    for rel in sorted(repo.files):
        text = read_text(repo.root, rel)
        if text is None:
            continue
        for number, line in enumerate(text.split("\n"), 1):
            for word in FORBIDDEN:
                if word in line:
                    fail(rel, number, f"mentions `{word}`: the repository must stand alone; "
                         f"write the fact in docs/ and cite its public source")


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().split("\n\n")[1], file=sys.stderr)
        return 2
    root, binary = os.path.abspath(argv[1]), argv[2]
    repo = Repo(root)
    check_commands(root, binary)
    check_doc_links(repo)
    check_code_references(repo)
    check_no_outside_reference(repo)
    if failures:
        for line in failures:
            print(line)
        print(f"docs_check: {len(failures)} failure(s)")
        return 1
    print("docs_check: every documented command, flag, link and path checks out")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
