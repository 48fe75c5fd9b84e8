# The Python module (pure ctypes) goes into the interpreter's site directory
# under the prefix (Debian: <prefix>/lib/python3/dist-packages); it then
# loads the installed soname.
py_inst = import('python').find_installation('/usr/bin/python3', required : false)
if py_inst.found()
  py_inst.install_sources(
    files('granjet/__init__.py', 'granjet/_core.py',
          'granjet/_handles.py', 'granjet/_lib.py'),
    subdir : 'granjet', pure : true)
endif

