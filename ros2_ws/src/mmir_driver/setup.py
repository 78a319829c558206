from setuptools import find_packages, setup

PACKAGE = 'mmir_driver'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', ['config/driver.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='MMIR maintainers',
    maintainer_email='maintainers@mmir-robot.org',
    description='MMIR hardware driver: the Cortex-M4 link over Wi-Fi/UDP or serial.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'driver_node = mmir_driver.driver_node:main',
        ],
    },
)
