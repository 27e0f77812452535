"""Cross-checks what the package uses against what package.xml declares.

rosdep installs only what package.xml names, so a dependency that the build,
a node, a launch file or a test uses without declaring it works on the
developer's machine and fails on a user's. This reads the uses off the
sources themselves:

- CMakeLists.txt: every find_package() and its COMPONENTS (build);
- the Rust crates' build scripts: pkg-config probes (the module and
  pkg-config itself) and bindgen, which needs libclang (build);
- C++ sources: the package of every #include <pkg/...> (build; tests: test);
- launch files: every pkg="..." and $(find ...), and the plugins named as
  pkg/Class in their values (exec; tests/*.test: test);
- config/*.yaml: the packages of the plugins move_base loads
  (base_local_planner: pkg/Class, costmap layers' type: "pkg::Class") (exec);
- Python files: every import that is not the standard library, and the
  programs they run (xvfb-run, import, ...) — the scripts the package
  installs (exec) and the tests (test); the developer's scripts in scripts/
  that are not installed are not the user's;

and fails, naming the file and line, for each use whose rosdep key is not
declared with a fitting dependency type. Runs on Python 3.8 (the package's
Python files are checked with vermin); needs catkin_pkg.

Usage: check_package_deps.py PACKAGE_DIR DISTRIBUTION_YAML
(rosdistro's distribution file, e.g. noetic/distribution.yaml: its released
package names tell a ROS package's include or import from a system
library's; needs PyYAML).
"""

import ast
import os
import re
import sys
import sysconfig

from catkin_pkg.package import parse_package

# Uses that need no key, each with the reason.
EXEMPT = {
    # Ubuntu 20.04's cargo is older than the locked crates need; users install
    # Rust with rustup (README), and CMake checks the version at configure time.
    "cargo": "installed with rustup, checked by CMakeLists.txt",
    # The package itself.
    "nbv_planner": "this package",
    # catkin's own gtest, through add_rostest_gtest.
    "gtest": "provided by catkin",
}

# An include or import prefix that is not the rosdep key of its package.
PREFIX_KEY = {
    "ros": "roscpp",  # <ros/ros.h>
    "boost": "boost",
    "octomap": "octomap",
    "yaml": "python3-yaml",
}

# Programs the Python files run, by the key that installs them.
PROGRAM_KEY = {
    "Xvfb": "xvfb",
    "xvfb-run": "xvfb",
    "import": "imagemagick",
    "identify": "imagemagick",
    "rosrun": "rosbash",
    "rosnode": "rosnode",
    "rostopic": "rostopic",
}

# Which dependency types satisfy a use of each kind.
SATISFIES = {
    "build": ("build", "buildtool"),
    "exec": ("exec",),
    "test": ("test", "build", "exec"),
}

# Directories not built with the package (fallback headers stand in for
# nav_core where there is none; the navfn benchmark is built by its own script).
SKIP_DIRS = ("cpp_plugin/fallback", "cpp_plugin/bench")


def declared(pkg):
    """The declared keys by dependency type."""
    out = {"build": set(), "exec": set(), "test": set(), "buildtool": set()}
    for d in pkg.build_depends + pkg.build_export_depends:
        out["build"].add(d.name)
    for d in pkg.exec_depends:
        out["exec"].add(d.name)
    for d in pkg.test_depends:
        out["test"].add(d.name)
    for d in pkg.buildtool_depends:
        out["buildtool"].add(d.name)
    return out


def files(root, subdir, suffixes):
    top = os.path.join(root, subdir)
    for dirpath, dirnames, filenames in os.walk(top):
        rel = os.path.relpath(dirpath, root)
        dirnames[:] = [d for d in dirnames if not os.path.join(rel, d).startswith(SKIP_DIRS)]
        for f in sorted(filenames):
            if f.endswith(suffixes):
                yield os.path.join(dirpath, f)


def lines(path):
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            yield n, line


def cmake_uses(root):
    """find_package() names and their COMPONENTS, with their lines."""
    path = os.path.join(root, "CMakeLists.txt")
    with open(path, encoding="utf-8") as f:
        text = f.read()
    for m in re.finditer(r"find_package\s*\(([^)]*)\)", text):
        line = text.count("\n", 0, m.start()) + 1
        words = m.group(1).split()
        names = [words[0]]
        if "COMPONENTS" in words:
            for w in words[words.index("COMPONENTS") + 1 :]:
                if w.startswith("${"):
                    names += cmake_list(text, w[2:-1])
                elif w.isupper():
                    break
                else:
                    names.append(w)
        kind = "test" if words[0] == "rostest" else "build"
        for n in names:
            yield path, line, n.lower() if n == "Boost" else n, kind
    for m in re.finditer(r"find_program\s*\(\s*\w+\s+(\w+)", text):
        yield path, text.count("\n", 0, m.start()) + 1, m.group(1), "build"


def cmake_list(text, var):
    m = re.search(r"set\s*\(\s*%s\s+([^)]*)\)" % re.escape(var), text)
    return m.group(1).split() if m else []


def rust_uses(root):
    """pkg-config probes in build scripts; bindgen's libclang."""
    for path in files(root, "rust", ("build.rs", "Cargo.toml")):
        for n, line in lines(path):
            if path.endswith("build.rs"):
                for m in re.finditer(r'\.probe\(\s*"([^"]+)"', line):
                    yield path, n, m.group(1), "build"
                    yield path, n, "pkg-config", "build"
            elif re.match(r"\s*bindgen\s*=", line):
                yield path, n, "libclang-dev", "build"


def cpp_uses(root):
    for subdir, kind in (("cpp_plugin", "build"), ("tests", "test")):
        for path in files(root, subdir, (".cpp", ".h", ".hpp")):
            for n, line in lines(path):
                m = re.match(r'\s*#\s*include\s*[<"]([A-Za-z0-9_]+)/', line)
                if m:
                    yield path, n, PREFIX_KEY.get(m.group(1), m.group(1)), kind


def launch_uses(root, ros_packages):
    """Nodes and $(find)s; and plugins named pkg/Class in values (a planner)."""
    for subdir, kind in (("launch", "exec"), ("tests", "test")):
        for path in files(root, subdir, (".launch", ".test", ".xml")):
            for n, line in lines(path):
                for m in re.finditer(r'\bpkg="([^"$]+)"|\$\(find ([A-Za-z0-9_]+)\)', line):
                    yield path, n, m.group(1) or m.group(2), kind
                for m in re.finditer(r'\b(?:value|default)="([A-Za-z0-9_]+)/[A-Za-z0-9_]+"', line):
                    if m.group(1) in ros_packages:
                        yield path, n, m.group(1), kind


def stdlib_module(name):
    if name in sys.builtin_module_names:
        return True
    stdlib = sysconfig.get_paths()["stdlib"]
    for cand in (os.path.join(stdlib, name + ".py"), os.path.join(stdlib, name)):
        if os.path.exists(cand):
            return True
    dynload = os.path.join(stdlib, "lib-dynload")
    return os.path.isdir(dynload) and any(f.split(".")[0] == name for f in os.listdir(dynload))


def config_uses(root):
    for path in files(root, "config", (".yaml",)):
        for n, line in lines(path):
            for m in re.finditer(r'\b(?:base_local_planner|base_global_planner):\s*"?(\w+)/|\btype:\s*"?(\w+)::', line):
                yield path, n, m.group(1) or m.group(2), "exec"


def installed_python(root):
    """The Python programs CMakeLists.txt installs."""
    with open(os.path.join(root, "CMakeLists.txt"), encoding="utf-8") as f:
        text = f.read()
    out = set()
    for m in re.finditer(r"catkin_install_python\s*\(\s*PROGRAMS([^)]*)\)", text):
        out.update(os.path.join(root, w) for w in m.group(1).split() if w.endswith(".py"))
    return out


def python_uses(root, ros_packages):
    installed = installed_python(root)
    # The package's own modules (a test importing another test's helpers,
    # or scripts/nbv_soak.py) need no key.
    own = {os.path.splitext(os.path.basename(p))[0] for d in ("scripts", "tests") for p in files(root, d, (".py",))}
    for subdir, kind in (("scripts", "exec"), ("tests", "test")):
        for path in files(root, subdir, (".py",)):
            if kind == "exec" and path not in installed:
                continue
            with open(path, encoding="utf-8") as f:
                tree = ast.parse(f.read(), path)
            for node in ast.walk(tree):
                names = []
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                for name in names:
                    top = name.split(".")[0]
                    if stdlib_module(top) or top in own:
                        continue
                    if top in PREFIX_KEY:
                        key = PREFIX_KEY[top]
                    elif top in ros_packages:
                        key = top
                    else:
                        key = "python3-" + top.replace("_", "-")
                    yield path, node.lineno, key, kind
                # Programs started with subprocess or looked up with shutil.which.
                if isinstance(node, ast.Call) and node.args:
                    first = node.args[0]
                    if isinstance(first, ast.List) and first.elts:
                        first = first.elts[0]
                    if isinstance(first, ast.Constant) and isinstance(first.value, str):
                        if first.value in PROGRAM_KEY and dotted(node.func).startswith(("subprocess.", "shutil.which")):
                            yield path, node.lineno, PROGRAM_KEY[first.value], kind


def released_packages(distribution_yaml):
    """The package names a rosdistro distribution file releases."""
    import yaml

    with open(distribution_yaml, encoding="utf-8") as f:
        repos = yaml.safe_load(f)["repositories"]
    names = set()
    for name, repo in repos.items():
        names.update((repo.get("release") or {}).get("packages", [name]))
    return names


def dotted(func):
    """`subprocess.run` for the call subprocess.run(...)."""
    parts = []
    while isinstance(func, ast.Attribute):
        parts.append(func.attr)
        func = func.value
    if isinstance(func, ast.Name):
        parts.append(func.id)
    return ".".join(reversed(parts))


def main(argv):
    if len(argv) != 3:
        print("usage: check_package_deps.py PACKAGE_DIR DISTRIBUTION_YAML", file=sys.stderr)
        return 2
    root = argv[1]
    ros_packages = released_packages(argv[2])
    pkg = parse_package(os.path.join(root, "package.xml"))
    have = declared(pkg)
    uses = []
    for gen in (cmake_uses(root), rust_uses(root), cpp_uses(root), launch_uses(root, ros_packages), config_uses(root)):
        uses.extend(gen)
    uses.extend(python_uses(root, ros_packages))
    problems = []
    used = set()
    for path, line, key, kind in uses:
        used.add(key)
        if key in EXEMPT:
            continue
        if key == pkg.name:
            continue
        if not any(key in have[t] for t in SATISFIES[kind]):
            need = " or ".join("<%s_depend>" % t for t in SATISFIES[kind])
            problems.append(
                "%s:%d: uses '%s' (%s), which package.xml does not declare (%s)"
                % (os.path.relpath(path, root), line, key, kind, need)
            )
    for p in problems:
        print("check_package_deps: " + p)
    all_declared = set().union(*have.values())
    unused = sorted(all_declared - used - {"catkin"})
    if unused:
        print("check_package_deps: declared but not found in any source (fine for metapackage-like uses): "
              + ", ".join(unused))
    print("check_package_deps: %d uses of %d keys checked, %d undeclared" % (len(uses), len(used), len(problems)))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
