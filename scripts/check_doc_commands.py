#!/usr/bin/python3
"""Runs every command line that README.md and docs/*.md show, as far as a test can:

  * a tool of this package (fiv_*, a standalone node, rosrun fluid_in_video X): a synopsis (with
    [optional] parts, a|b choices, ... or <placeholders>) must name only flags and keys the tool's
    --help lists; a concrete line must parse (the tool with --parse-only: flags, values, required
    options; a line quoted inside a sentence may leave required options out) and, when it is in
    CHEAP, really runs and must exit 0;
  * roslaunch fluid_in_video X.launch name:=value ...: every name is an <arg> of X.launch, and
    roslaunch --dump-params processes the line without an error;
  * rosrun dynamic_reconfigure dynparam and other packages' tools: the executable exists;
  * bash scripts/X.sh / scripts/X: the script exists (and is executable when run directly).
The README's own-footage line runs on two small clips and a calibration made here (fixtures()).

usage: scripts/check_doc_commands.py BUILD_DIR [SOURCE_DIR]   (BUILD_DIR/devel sourced first)
Prints one line per command; exit 0 when all pass, 1 otherwise.
"""
import os
import re
import shlex
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

PKG = 'fluid_in_video'
# Concrete lines cheap enough to run for real here (seconds), by their text after normalising.
CHEAP = {
    'fiv_synth --self-check',
    'fiv_eval_flow --score est.flo gt.flo',
    'fiv_make_bag --left left.mp4 --right right.mp4 --stereo_calibration stereo.yml --output scene.bag',
}
# Words that mark a line as a synopsis rather than a command to run.
SYNOPSIS = re.compile(r'\[|\]|\||\.\.\.|…|<[A-Za-z_ ]+>|\b[A-Z][A-Z_]{1,}\b(?!\.)')


def commands(path):
    """(line number, text) of the command lines in a Markdown file: fenced blocks (backslash
    continuations joined) and inline code spans that start with a command."""
    out = []
    lines = open(path).read().split('\n')
    fence = False
    pending, start = '', 0
    for n, line in enumerate(lines, 1):
        if line.strip().startswith('```'):
            fence = not fence
            continue
        if fence:
            text = line.rstrip()
            if pending:
                text = pending + ' ' + text.strip()
            else:
                start = n
            if text.endswith('\\'):
                pending = text[:-1].rstrip()
                continue
            pending = ''
            if looks_like_command(text.strip()):
                out.append((start, text.strip(), False))
    # Inline spans (they may break across lines), outside the fenced blocks; one word alone names
    # a tool rather than running it.
    prose, fence = [], False
    for line in lines:
        if line.strip().startswith('```'):
            fence = not fence
            prose.append('')
        else:
            prose.append('' if fence else line)
    text = '\n'.join(prose)
    for m in re.finditer(r'`([^`]+)`', text):
        span = ' '.join(m.group(1).split())
        if looks_like_command(span) and len(span.split()) > 1:
            out.append((text.count('\n', 0, m.start()) + 1, span, True))
    return sorted(out)


def looks_like_command(s):
    s = strip_comment(s)
    return bool(re.match(r'(sudo )?(rosrun |roslaunch |bash scripts/|scripts/\S+\.(sh|py)|blender -b|fiv_[a-z_]+( |$))', s))


def fixtures(tmp):
    """The files the README's own-footage line names (left.mp4, right.mp4, stereo.yml): two
    8-frame 64x48 clips of a textured plane 2 m away seen 0.1 m apart, and their stereo calibration."""
    import cv2
    import numpy as np
    rng = np.random.RandomState(1)
    texture = cv2.resize(rng.randint(0, 255, (24, 32, 3)).astype(np.uint8), (96, 48), interpolation=cv2.INTER_NEAREST)
    f, baseline, depth = 60.0, 0.1, 2.0
    shift = int(round(f * baseline / depth))  # 3 px of disparity
    for name, x0 in (('left.mp4', shift), ('right.mp4', 0)):
        w = cv2.VideoWriter(os.path.join(tmp, name), cv2.VideoWriter_fourcc(*'mp4v'), 10, (64, 48))
        for k in range(8):
            w.write(np.roll(texture, k, axis=1)[:, x0:x0 + 64])
        w.release()
    fs = cv2.FileStorage(os.path.join(tmp, 'stereo.yml'), cv2.FILE_STORAGE_WRITE)
    K = np.array([[f, 0, 32], [0, f, 24], [0, 0, 1]], np.float64)
    for k, v in (('K1', K), ('K2', K), ('D1', np.zeros((1, 5))), ('D2', np.zeros((1, 5))), ('R', np.eye(3)),
                 ('T', np.array([[-baseline], [0.0], [0.0]]))):
        fs.write(k, v)
    fs.write('image_width', 64)
    fs.write('image_height', 48)
    fs.release()


def strip_comment(s):
    return re.sub(r'\s+#\s.*$', '', s).strip()


def package_executables(build):
    d = os.path.join(build, 'devel', 'lib', PKG)
    return {f for f in os.listdir(d) if os.access(os.path.join(d, f), os.X_OK) and not f.endswith('.so')}


def launch_args(path):
    root = ET.parse(path).getroot()
    return {a.get('name') for a in root.findall('arg')}


class Checker:
    def __init__(self, build, src):
        self.build, self.src = build, src
        self.exes = package_executables(build)
        self.help = {}
        self.tmp = tempfile.mkdtemp(prefix='fiv_doc_commands.')
        self.results = []

    def run(self, argv, timeout=120, cwd=None):
        try:
            p = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout,
                               cwd=cwd or self.tmp, text=True)
            return p.returncode, p.stdout
        except subprocess.TimeoutExpired:
            return 124, 'timed out after %d s' % timeout

    def exe(self, tool):
        return os.path.join(self.build, 'devel', 'lib', PKG, tool)

    def tool_help(self, tool):
        if tool not in self.help:
            rc, out = self.run([self.exe(tool), '--help'], timeout=30)
            self.help[tool] = (rc, out)
        return self.help[tool]

    def check_tool(self, tool, args, text, inline):
        rc, out = self.tool_help(tool)
        if rc != 0:
            return False, '%s --help exits %d: %s' % (tool, rc, out.strip()[-200:])
        flags = set(re.findall(r'--([A-Za-z][A-Za-z0-9_-]*)', out))
        joined = ' ' + ' '.join(args)
        named = set(re.findall(r'(?:^|\s|\[|\()--([A-Za-z][A-Za-z0-9_-]*)', joined))
        keys = set(re.findall(r'(?:^|\s|\[)([a-z][a-z0-9_]*)=', joined)) - {'key'}  # `key=value`: a placeholder
        unknown = sorted((named | keys) - flags)
        if unknown:
            return False, 'not in %s --help: %s' % (tool, ', '.join('--' + u for u in unknown))
        if SYNOPSIS.search(' '.join(args)):
            return True, 'synopsis: every flag and key is in --help'
        line = ' '.join([tool] + args)
        if line in CHEAP:
            if tool == 'fiv_eval_flow':
                return self.run_flow_score(tool, args)
            if tool == 'fiv_make_bag':
                fixtures(self.tmp)
            rc, out = self.run([self.exe(tool)] + args, timeout=300)
            return rc == 0, 'ran, exit %d: %s' % (rc, out.strip().split('\n')[-1][-200:])
        if 'parse-only' not in flags:
            return True, 'flags in --help (the tool has no --parse-only yet)'
        # --parse-only first: after a flag that lacks its value it would be taken as that value.
        rc, out = self.run([self.exe(tool), '--parse-only'] + args, timeout=30)
        if rc != 0 and inline and re.search(r'is required but missing|required argument for option .* is missing', out):
            return True, 'a partial line in the prose: its flags are in --help'
        return rc == 0, 'parses (--parse-only)' if rc == 0 else 'does not parse: ' + out.strip()[-300:]

    def run_flow_score(self, tool, args):
        """`fiv_eval_flow --score est.flo gt.flo` on two equal made-up .flo files: EPE 0."""
        import numpy as np
        h, w = 6, 8
        flow = np.dstack([np.full((h, w), 0.5, np.float32), np.full((h, w), -0.25, np.float32)])
        for name in args[1:3]:
            with open(os.path.join(self.tmp, name), 'wb') as f:
                np.array([202021.25], np.float32).tofile(f)
                np.array([w, h], np.int32).tofile(f)
                flow.tofile(f)
        rc, out = self.run([self.exe(tool)] + args, timeout=60)
        return rc == 0 and 'EPE 0.0000' in out, 'ran on two equal flows: %s' % out.strip()

    def check(self, where, text, inline=False):
        s = strip_comment(text)
        s = re.sub(r'^sudo ', '', s)
        words = shlex.split(s.replace('…', '...'), posix=True) if s.count('"') % 2 == 0 else s.split()
        if not words:
            return
        if words[0] == 'rosrun' and len(words) >= 3:
            if words[1] == PKG:
                words = words[2:]
            else:
                rc, out = self.run(['rosrun', '--prefix', 'echo', words[1], words[2]], timeout=30)
                self.result(where, text, rc == 0, 'executable of %s found' % words[1] if rc == 0 else out.strip()[-200:])
                return
        if words[0] == 'roslaunch':
            self.result(where, text, *self.check_launch(words[1:]))
            return
        if words[0] == 'bash' and len(words) > 1:
            path = os.path.join(self.src, words[1])
            self.result(where, text, os.path.isfile(path), 'script exists' if os.path.isfile(path) else 'no ' + words[1])
            return
        if words[0].startswith('scripts/'):
            path = os.path.join(self.src, words[0])
            ok = os.path.isfile(path) and os.access(path, os.X_OK)
            self.result(where, text, ok, 'script exists, executable' if ok else 'no executable ' + words[0])
            return
        if words[0] == 'blender':
            m = [w for w in words if w.endswith('.py')]
            ok = bool(m) and os.path.isfile(os.path.join(self.src, m[0]))
            self.result(where, text, ok, 'importer script exists' if ok else 'no script in the line')
            return
        if words[0] in self.exes:
            self.result(where, text, *self.check_tool(words[0], words[1:], text, inline))
            return
        if inline and words[0].startswith('fiv_'):
            return  # a name in the prose (fiv_world, a library), not a command
        self.result(where, text, False, 'unknown command %s' % words[0])

    def check_launch(self, args):
        if len(args) < 2 or args[0] != PKG:
            if args and args[0].endswith('.launch'):
                return False, 'roslaunch of a file path, not of the package'
            return False, 'not a roslaunch of %s' % PKG
        path = os.path.join(self.src, 'launch', args[1])
        if not os.path.isfile(path):
            return False, 'no launch/%s' % args[1]
        declared = launch_args(path)
        given = [a for a in args[2:] if ':=' in a]
        unknown = sorted({a.split(':=')[0].strip('[') for a in given} - declared)
        if unknown:
            return False, 'not an <arg> of %s: %s' % (args[1], ', '.join(unknown))
        if SYNOPSIS.search(' '.join(args[2:]).replace('/abs/', '/')):
            return True, 'synopsis: every argument declared'
        rc, out = self.run(['roslaunch', '--dump-params', PKG, args[1]] + given, timeout=60)
        bad = rc != 0 or re.search(r'RLException|Invalid <arg>|Arg xml is|ERROR', out)
        return not bad, 'roslaunch --dump-params processes it' if not bad else out.strip()[-300:]

    def result(self, where, text, ok, why):
        self.results.append(ok)
        print('%s %s: %s -- %s' % ('ok  ' if ok else 'FAIL', where, text, why))


def main():
    build = os.path.abspath(sys.argv[1])
    src = os.path.abspath(sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), '..'))
    c = Checker(build, src)
    files = [os.path.join(src, 'README.md')] + sorted(
        os.path.join(src, 'docs', f) for f in os.listdir(os.path.join(src, 'docs')) if f.endswith('.md'))
    seen = set()
    for path in files:
        for n, text, inline in commands(path):
            key = strip_comment(text)
            if key in seen:
                continue
            seen.add(key)
            c.check('%s:%d' % (os.path.relpath(path, src), n), text, inline)
    failed = c.results.count(False)
    print('check_doc_commands: %d command lines of README.md and docs/, %d failed' % (len(c.results), failed))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
