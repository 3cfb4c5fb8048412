"""ament_python package setup for grasp_planner_ros (pip in a venv, or colcon)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'grasp_planner_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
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
