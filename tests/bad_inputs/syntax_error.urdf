<robot name="bad"><link name="base"></robot>
