"""The operator's side: the tool-protocol client, the operator commands and the dashboard.

Everything here talks to a running GCS only over the tool protocol (signed MAVLink, the
operator identity): `console.client.GcsClient` is the one client, `console.cli` the
`acw task` / `status` / … commands on it, `console.dashboard` the Textual dashboard on it.
Nothing here imports the GCS's own code.
"""
