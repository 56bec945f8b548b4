#!/usr/bin/python3
"""Checks that package.xml matches the code: every package the code uses is declared with a tag
that covers the use, and every declared package is used.

Uses, read from the source tree:
  build  #include <pkg/...> in src/ and include/, find_package / pkg_check_modules in CMakeLists.txt
         and cmake/ (test-only blocks count as test), add_message_files (message_generation); a
         catkin component that CMake finds must be declared, but finding it alone is no use
  run    import lines of the Python that is installed or that launch files start (scripts/, src/),
         pkg="..." and nodelets loaded from other packages in launch/*.launch, <machine> tags (paramiko), executables the code and the
         installed scripts run (ffmpeg, rosbag), generated messages (message_runtime)
  test   all of the above under test/ (and the test-only CMake)
A ROS package is any name with /usr/share/<name>/package.xml (Debian's ROS); other libraries
and tools map to their rosdep keys through SYSTEM below. A Python module that is none of these,
not the standard library and not a module of this repository is reported too, so the map stays
complete.

Tags that cover a use: build -> depend, build_depend; run -> depend, exec_depend; test -> any of
depend, build_depend, exec_depend, test_depend.

usage: scripts/check_package_xml.py [SOURCE_DIR]   exit 0 when package.xml matches, 1 otherwise
"""
import os
import re
import sys
import xml.etree.ElementTree as ET

# rosdep key -> what shows it is used.
SYSTEM = {
    'eigen': dict(includes=['Eigen'], cmake=['Eigen3']),
    'libopencv-dev': dict(includes=['opencv2'], cmake=['OpenCV']),
    'libpcl-all-dev': dict(includes=['pcl'], cmake=['PCL']),
    'libopenvdb-dev': dict(includes=['openvdb'], cmake=['OpenVDB']),
    'tbb': dict(includes=['tbb'], cmake=['TBB']),
    'cgal': dict(includes=['CGAL'], cmake=['CGAL']),
    'libmaxflow-dev': dict(includes=['maxflow.h'], pkgconfig=['maxflow']),
    'boost': dict(includes=['boost'], cmake=['Boost']),
    'libegl-dev': dict(includes=['EGL']),
    'opengl': dict(includes=['GL'], cmake=['OpenGL']),
    'libgles-dev': dict(includes=['GLES2', 'GLES3']),
    'yaml-cpp': dict(includes=['yaml-cpp'], cmake=['yaml-cpp']),
    'gtest': dict(includes=['gtest'], cmake=['GTest']),
    'python3-numpy': dict(imports=['numpy']),
    'python3-opencv': dict(imports=['cv2']),
    'python3-rospkg': dict(imports=['rospkg']),
    'python3-paramiko': dict(launch=['<machine ']),
    'ffmpeg': dict(commands=['ffmpeg', 'ffprobe']),
    'xvfb': dict(commands=['Xvfb', 'xvfb-run']),
}
# Declared on purpose without a use in this tree yet: name -> why (printed). An entry whose package
# has become used is reported, so that the list does not outlive its reason.
KEEP = {
    'diagnostic_msgs': 'engineer "stages" publishes the stages\' diagnostics through it (issue 19)',
}
# Scripts that are developer tools, not part of the package (not installed, not started by a
# launch file or a test): what they run is not a dependency of the package.
DEV_SCRIPTS = {'rviz_pipeline_shot.sh', 'two_host_check.sh', 'live_memory_bench.sh', 'headless_ros_env.sh',
               'install_deps.sh', 'build.sh', 'demo.sh', 'test.sh', 'check_install_space.sh',
               'check_package_xml.py', 'check_doc_commands.py', 'check_blender_import.sh', 'rviz_completion_shot.sh',
               'rviz_visual_hull_shot.sh', 'blender_import_fiv.py'}
# Python 2 names imported only as a fallback (try: ... except ImportError).
PY2_FALLBACKS = {'xmlrpclib'}
COVER = {'build': {'depend', 'build_depend'}, 'run': {'depend', 'exec_depend'},
         'test': {'depend', 'build_depend', 'exec_depend', 'test_depend', 'build_export_depend'}}
SKIP_DIRS = {'.git', '__pycache__', 'bags', 'docs'}


def is_ros_package(name):
    return os.path.isfile('/usr/share/%s/package.xml' % name)


def walk(root, exts):
    for d, dirs, files in os.walk(root):
        dirs[:] = [x for x in dirs if x not in SKIP_DIRS and not x.startswith('build')]
        for f in files:
            if f.endswith(exts):
                yield os.path.join(d, f)


def kind_of(rel, default):
    return 'test' if rel.startswith('test/') or '/test/' in rel else default


class Uses:
    def __init__(self):
        self.uses = {}      # dep -> {kind: [evidence]}
        self.strong = set()  # deps with a use beyond being found by CMake

    def add(self, dep, kind, where, weak=False):
        self.uses.setdefault(dep, {}).setdefault(kind, []).append(where)
        if not weak:
            self.strong.add(dep)


def cmake_test_blocks(text):
    """Character ranges of the if(CATKIN_ENABLE_TESTING ...) blocks (nesting aware)."""
    ranges, depth, start = [], 0, None
    for m in re.finditer(r'^\s*(if|endif)\s*\(([^)]*)', text, re.M):
        if m.group(1) == 'if':
            if start is None and 'CATKIN_ENABLE_TESTING' in m.group(2):
                start, depth = m.start(), 0
            elif start is not None:
                depth += 1
        elif start is not None:
            if depth == 0:
                ranges.append((start, m.end()))
                start = None
            else:
                depth -= 1
    return ranges


def scan(src, local_modules):
    u = Uses()
    own = 'fluid_in_video'
    # C++ includes.
    for path in walk(src, ('.cpp', '.h', '.hpp', '.c')):
        rel = os.path.relpath(path, src)
        for n, line in enumerate(open(path, errors='replace'), 1):
            m = re.match(r'\s*#\s*include\s*<([^>]+)>', line)
            if not m:
                continue
            inc = m.group(1)
            first = inc.split('/')[0]
            where = '%s:%d' % (rel, n)
            kind = kind_of(rel, 'build')
            if first == 'ros' and '/' in inc:
                u.add('roscpp', kind, where)
            elif '/' in inc and first != own and is_ros_package(first):
                u.add(first, kind, where)
            else:
                for key, ev in SYSTEM.items():
                    if first in ev.get('includes', []) or inc in ev.get('includes', []):
                        u.add(key, kind, where)
    # CMake.
    for path in [os.path.join(src, 'CMakeLists.txt')] + list(walk(os.path.join(src, 'cmake'), ('.cmake',))):
        rel = os.path.relpath(path, src)
        text = open(path).read()
        tests = cmake_test_blocks(text)
        for m in re.finditer(r'(find_package|pkg_check_modules)\s*\(([^)]*)\)', text):
            line = text.count('\n', 0, m.start()) + 1
            kind = 'test' if any(a <= m.start() < b for a, b in tests) else 'build'
            words = m.group(2).split()
            args = [w for w in words if not w.startswith('$')]
            where = '%s:%d' % (rel, line)
            if m.group(1) == 'pkg_check_modules':
                for key, ev in SYSTEM.items():
                    if any(a in ev.get('pkgconfig', []) for a in args):
                        u.add(key, kind, where)
                continue
            name = args[0]
            if name == 'catkin':
                comps = args[args.index('COMPONENTS') + 1:] if 'COMPONENTS' in args else []
                for c in comps:
                    u.add(c, kind, where + ' (catkin component)', weak=True)
                continue
            if is_ros_package(name):
                u.add(name, kind, where)
            for key, ev in SYSTEM.items():
                if name in ev.get('cmake', []):
                    u.add(key, kind, where)
        # ${FIV_CATKIN_COMPONENTS}: the list the catkin find_package names.
        for m in re.finditer(r'set\(FIV_CATKIN_COMPONENTS([^)]*)\)', text):
            line = text.count('\n', 0, m.start()) + 1
            for c in m.group(1).split():
                u.add(c, 'build', '%s:%d (catkin component)' % (rel, line), weak=True)
        if re.search(r'add_message_files\s*\(', text):
            u.add('message_generation', 'build', rel + ' (add_message_files)')
            u.add('message_runtime', 'run', rel + ' (generated messages)')
        if re.search(r'catkin_add_gtest|add_rostest', text):
            u.add('rostest' if 'add_rostest' in text else 'gtest', 'test', rel)
    # Python imports.
    for path in walk(src, ('.py',)):
        rel = os.path.relpath(path, src)
        if os.path.basename(path) in DEV_SCRIPTS:
            continue
        for n, line in enumerate(open(path, errors='replace'), 1):
            m = re.match(r'\s*(?:from\s+([A-Za-z0-9_.]+)\s+import|import\s+([A-Za-z0-9_., ]+))', line)
            if not m:
                continue
            mods = [m.group(1)] if m.group(1) else [x.split(' as ')[0] for x in m.group(2).split(',')]
            for mod in mods:
                top = mod.strip().split('.')[0]
                if not top or top == own or top in sys.stdlib_module_names or top in local_modules or top in PY2_FALLBACKS:
                    continue
                where = '%s:%d' % (rel, n)
                kind = kind_of(rel, 'run')
                if is_ros_package(top):
                    u.add(top, kind, where)
                    continue
                keys = [k for k, ev in SYSTEM.items() if top in ev.get('imports', [])]
                for k in keys:
                    u.add(k, kind, where)
                if not keys:
                    u.add('?python:' + top, kind, where)
    # Launch files: packages of nodes, <machine> tags.
    for path in list(walk(os.path.join(src, 'launch'), ('.launch', '.xml'))) + list(walk(os.path.join(src, 'test'), ('.test', '.launch'))):
        rel = os.path.relpath(path, src)
        kind = kind_of(rel, 'run')
        text = open(path).read()
        for m in re.finditer(r'<(?:node|test)\b[^>]*\bpkg="([^"$]+)"', text):
            if m.group(1) != own:
                u.add(m.group(1), kind, '%s:%d' % (rel, text.count('\n', 0, m.start()) + 1))
        for m in re.finditer(r'args="(?:load|standalone) ([A-Za-z0-9_]+)/', text):  # nodelets of other packages
            if m.group(1) != own:
                u.add(m.group(1), kind, '%s:%d (nodelet)' % (rel, text.count('\n', 0, m.start()) + 1))
        if text.strip():
            u.add('roslaunch', kind, rel)
        for key, ev in SYSTEM.items():
            for pat in ev.get('launch', []):
                if pat in text:
                    u.add(key, kind, rel + ' (%s)' % pat.strip())
    # Executables run by the code and by the installed scripts and tests.
    for path in list(walk(src, ('.cpp', '.sh', '.py'))):
        rel = os.path.relpath(path, src)
        if os.path.basename(path) in DEV_SCRIPTS:
            continue
        text = open(path, errors='replace').read()
        kind = kind_of(rel, 'run')
        for key, ev in SYSTEM.items():
            for cmd in ev.get('commands', []):
                if re.search(r'(^|[\s"\'(/])%s([\s"\')]|$)' % re.escape(cmd), text):
                    u.add(key, kind, rel + ' (runs %s)' % cmd)
        if re.search(r'["\s]rosbag["\s,]', text) and (rel.endswith('.cpp') or rel.endswith('.sh')):
            if 'posix_spawnp' in text or rel.endswith('.sh'):
                u.add('rosbag', kind, rel + ' (runs rosbag)')
    return u.uses, u.strong


def declared(src):
    root = ET.parse(os.path.join(src, 'package.xml')).getroot()
    out = {}
    for el in root:
        if el.tag.endswith('depend') and el.text:
            out.setdefault(el.text.strip(), set()).add(el.tag)
    return out


def main():
    src = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), '..'))
    local = {os.path.splitext(f)[0] for p in walk(src, ('.py',)) for f in [os.path.basename(p)]}
    uses, strong = scan(src, local)
    decl = declared(src)
    problems = []
    for dep in sorted(uses):
        kinds = uses[dep]
        if dep.startswith('?python:'):
            problems.append('unknown Python module %s (add it to SYSTEM in %s): %s' %
                            (dep[8:], os.path.relpath(__file__, src), ', '.join(sum(kinds.values(), [])[:3])))
            continue
        if dep == 'fluid_in_video':
            continue
        tags = decl.get(dep, set())
        for kind in ('build', 'run', 'test'):
            if kind not in kinds:
                continue
            if dep == 'catkin' and 'buildtool_depend' in tags:
                continue
            if kind == 'build' and 'run' not in kinds and tags & COVER['build']:
                continue
            if not tags & COVER[kind]:
                tag = {'build': 'depend', 'run': 'exec_depend', 'test': 'test_depend'}[kind]
                problems.append('missing <%s>%s</%s>: used (%s) at %s' % (tag, dep, tag, kind, ', '.join(kinds[kind][:3])))
                break
    for dep in sorted(decl):
        if dep in uses and dep in strong:
            if dep in KEEP:
                problems.append('%s is used now: remove it from KEEP in %s' % (dep, os.path.relpath(__file__, src)))
            continue
        if dep == 'catkin':
            continue
        if dep in KEEP:
            print('check_package_xml: kept without a use yet: %s (%s)' % (dep, KEEP[dep]))
            continue
        problems.append('unused: <%s>%s</%s> (no include, import, launch node or command uses it)' %
                        (sorted(decl[dep])[0], dep, sorted(decl[dep])[0]))
    n_used = len([d for d in uses if not d.startswith('?')])
    for p in problems:
        print('check_package_xml: ' + p)
    if problems:
        print('check_package_xml: package.xml does not match the code: %d problems' % len(problems))
        return 1
    print('check_package_xml: package.xml matches the code (%d packages declared, %d used)' % (len(decl), n_used))
    return 0


if __name__ == '__main__':
    sys.exit(main())
