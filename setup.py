"""ament_python package setup for grasp_planner_ros (pip in a venv, or colcon).

Four compiled modules: the contact search's per-candidate loop (placer.cpp), its
candidates per frame (candidates.cpp), the collider's enclosed-space test (inside.cpp)
and the selection's test of hand shapes against a depth camera's points
(point_tests.cpp), built against the pinocchio, coal, eigenpy and boost.python that the
Python ``pinocchio`` package was built with: the ``pin`` wheel's cmeel prefix in a venv
(headers and libraries included; Eigen's headers from the ``cmeel-eigen`` wheel,
requirements-build.txt), or a ROS install's prefix (ros-jazzy-pinocchio; Eigen from
/usr/include/eigen3). Build them without pip's build isolation (``pip install
--no-build-isolation``), so that they see that pinocchio.
"""
import importlib.util
import sys
from glob import glob
from pathlib import Path

from setuptools import Extension, find_packages, setup

PACKAGE = 'grasp_planner_ros'


def pinocchio_prefix() -> Path:
    """Return the importable pinocchio's install prefix (PREFIX/lib/pythonX.Y/site-packages)."""
    spec = importlib.util.find_spec('pinocchio')
    if spec is None or spec.origin is None:
        raise SystemExit('setup.py: the placer extension needs pinocchio importable (pip '
                         'install pin, or a ROS install with ros-jazzy-pinocchio sourced), '
                         'and pip run with --no-build-isolation')
    return Path(spec.origin).resolve().parents[4]


def coal_definitions(lib: Path) -> list[tuple[str, str | None]]:
    """Return the -D flags of coal's pkg-config file (lib/pkgconfig/coal.pc), as macros."""
    pc = lib / 'pkgconfig' / 'coal.pc'
    flags = next((line.split(':', 1)[1].split() for line in pc.read_text().splitlines()
                  if line.startswith('Cflags:')), []) if pc.exists() else []
    return [tuple(f[2:].split('=', 1)) if '=' in f else (f[2:], None)
            for f in flags if f.startswith('-D')]


def compiled_modules() -> list[Extension]:
    """Return the compiled modules (placer, candidates, inside, point_tests: module doc)."""
    import numpy
    prefix = pinocchio_prefix()
    eigen = [d for d in (prefix / 'include' / 'eigen3', Path('/usr/include/eigen3'))
             if (d / 'Eigen' / 'Core').exists()]
    if not eigen:
        raise SystemExit(f'setup.py: no Eigen headers in {prefix}/include/eigen3 or '
                         '/usr/include/eigen3 (pip install cmeel-eigen, or apt libeigen3-dev)')
    lib = prefix / 'lib'
    python = f'{sys.version_info.major}{sys.version_info.minor}'
    search = f'{PACKAGE}/core/search'
    common = dict(
        include_dirs=[str(prefix / 'include'), str(eigen[0]), numpy.get_include()],
        library_dirs=[str(lib)], runtime_library_dirs=[str(lib)],
        # No fused multiply-adds: the arithmetic rounds as the Python code's does.
        extra_compile_args=['-std=c++17', '-O2', '-ffp-contract=off', '-w'], language='c++')
    with_pinocchio = dict(
        libraries=['pinocchio_default', 'pinocchio_collision', 'coal', 'eigenpy',
                   f'boost_python{python}'],
        # The definitions pinocchio's CMake targets export, and coal's (its pkg-config
        # file): the layouts of Model, GeometryData and coal's requests depend on them.
        define_macros=[('PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION', None),
                       ('PINOCCHIO_WITH_COLLISION', None), ('PINOCCHIO_WITH_HPP_FCL', None),
                       ('BOOST_MPL_LIMIT_LIST_SIZE', '30'), ('BOOST_MPL_LIMIT_VECTOR_SIZE', '30'),
                       ('BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS', None),
                       ('BOOST_FUSION_INVOKE_MAX_ARITY', '12'), *coal_definitions(lib)],
        **common)

    def extension(source: str, **kwargs) -> Extension:
        folder, name = source.rsplit('/', 1)  # a/b/name.cpp -> module a.b._name
        return Extension(f"{folder.replace('/', '.')}._{name[:-len('.cpp')]}", [source],
                         **kwargs)

    return [extension(f'{search}/contact_search/placer.cpp', **with_pinocchio),
            extension(f'{search}/models/inside.cpp', **with_pinocchio),
            extension(f'{search}/contact_search/candidates.cpp',
                      libraries=['eigenpy', f'boost_python{python}'], **common),
            extension(f'{PACKAGE}/core/selection/point_tests.cpp',
                      libraries=['eigenpy', f'boost_python{python}'], **common)]


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    ext_modules=compiled_modules(),
    package_data={PACKAGE: ['resources/hands/*/*', 'resources/arms/*/*', 'resources/objects/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
        (f'share/{PACKAGE}/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='grasp_planner_ros developers',
    maintainer_email='grasp-planner@example.com',
    description='Dense, quality-ranked grasp lists for multi-fingered hands (ROS 2).',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': [
        'grasp-planner = grasp_planner_ros.cli:run',
        'grasp_planner_node = grasp_planner_ros.ros.node.plain_node:main',
        'grasp_planner_lifecycle_node = grasp_planner_ros.ros.node.lifecycle_node:main',
        'grasp_planner_demo = grasp_planner_ros.ros.clients.demo:main',
        'grasp_planner_soak = grasp_planner_ros.ros.clients.soak:main',
    ]},
)
