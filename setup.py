# Installs src/tf_node through catkin_python_setup(); never run directly.
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["tf_node"], package_dir={"": "src"}))
