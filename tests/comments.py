#!/usr/bin/env python3
"""Every comment in src/ names things that exist: a file named in a comment (foo.c, dir/foo.h)
is a file of the project or a header src/ includes, and a snake_case name in a comment that
begins with a module's prefix (sim_, exchange_, dynamics_, ...) is defined in src/, include/
or tests/. Exit 1 with
file:line for each name that is not."""
import os, re, sys

root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
scan = [os.path.join(root, d) for d in ('src', 'include')]
code_dirs = scan + [os.path.join(root, 'tests'), os.path.join(root, 'examples')]
comment = re.compile(r'/\*.*?\*/|//[^\n]*', re.S)

def sources(dirs, ends=('.c', '.h')):
    for top in dirs:
        for d, _, fs in os.walk(top):
            for f in fs:
                if f.endswith(ends):
                    yield os.path.join(d, f)

texts = {f: open(f, encoding='utf-8').read() for f in sources(scan)}
known_files = {os.path.basename(f) for f in sources(code_dirs, ('.c', '.h', '.py', '.sh', '.cfg', '.sweep', '.md'))}
known_files |= {os.path.basename(f) for f in sources([os.path.join(root, 'configs')], ('.cfg', '.sweep'))}
# headers configured by CMake (include/apfsim/apfsim.h.in) are known by the name they get
known_files |= {os.path.basename(f)[:-3] for f in sources(scan, ('.h.in',))}
code = ''
for f in sources(code_dirs, ('.c', '.h', '.py')):
    code += comment.sub(' ', open(f, encoding='utf-8').read())
identifiers = set(re.findall(r'\b[A-Za-z_]\w*\b', code))
includes = set(re.findall(r'#include\s*[<"]([^>"]+)[>"]', ''.join(texts.values())))
includes |= {os.path.basename(i) for i in includes}

# the modules' prefixes: a snake_case name in a comment that starts with one names a
# function, type or constant of apfsim, and must exist
prefixes = {os.path.basename(f).split('_')[0].split('.')[0] for f in texts} | {'apf', 'sim', 'duty', 'duties'}
bad = []
for f, t in sorted(texts.items()):
    rel = os.path.relpath(f, root)
    for m in comment.finditer(t):
        c, line = m.group(0), t.count('\n', 0, m.start()) + 1
        for name in re.findall(r'\b((?:[\w/]+/)?[A-Za-z_]\w*\.[ch])\b', c):
            if os.path.basename(name) not in known_files and name not in includes:
                bad.append(f'{rel}:{line}: names the file {name}, which src/ does not have')
        for name in set(re.findall(r'\b([a-z][a-z0-9]*_\w+)\b', c)):
            if name.split('_')[0] not in prefixes or name in identifiers:
                continue
            if name + '.c' in known_files or name + '.h' in known_files:
                continue
            if any(i.startswith(name.rstrip('_') + '_') for i in identifiers):
                continue  # a family: "checkpoint_put, _get" 
            bad.append(f'{rel}:{line}: names {name}, which is defined nowhere')
for b in bad:
    print(b)
print(f'comments: {len(texts)} files checked, {len(bad)} failed')
sys.exit(1 if bad else 0)
