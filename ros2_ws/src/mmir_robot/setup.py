from setuptools import find_packages, setup

PACKAGE = 'mmir_robot'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='MMIR maintainers',
    maintainer_email='maintainers@mmir-robot.org',
    description='The contract both MMIR backends keep: topics, odometry, command mapping.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
)
