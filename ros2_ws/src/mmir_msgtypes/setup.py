from setuptools import find_packages, setup

PACKAGE = 'mmir_msgtypes'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='MMIR maintainers',
    maintainer_email='maintainers@mmir-robot.org',
    description='ROS message types by name: their definitions and their Python classes.',
    license='Apache-2.0',
)
