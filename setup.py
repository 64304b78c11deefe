from glob import glob

from setuptools import find_packages, setup

package_name = 'ma1400_ik'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/urdf', glob('urdf/*.urdf')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools', 'numpy', 'PyYAML'],
    extras_require={'test': ['pytest', 'hypothesis'], 'plots': ['matplotlib'],
                    'bench': ['roboticstoolbox-python', 'ssik']},
    zip_safe=True,
    maintainer='ma1400_ik developers',
    maintainer_email='ma1400_ik@example.com',
    description='Inverse kinematics for the Yaskawa MA1400 (offset wrist), as a ROS 2 node.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'ik_node = ma1400_ik.node:main',
            'ma1400-ik = ma1400_ik.cli:main',
            'ma1400-ik-demo = ma1400_ik.demo:main',
        ],
    },
)
