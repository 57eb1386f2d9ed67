from setuptools import find_packages, setup

package_name = "leaf_bag"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Leafwind developers",
    maintainer_email="dev@leafwind.org",
    description=(
        "rosbag2-compatible MCAP bags: the format without ROS (writer, reader, info, "
        "reindex, export) and the recorder and player nodes."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = leaf_bag.recorder_node:main",
            "player = leaf_bag.player_node:main",
            "bag_export = leaf_bag.export_cli:main",
        ],
    },
)
